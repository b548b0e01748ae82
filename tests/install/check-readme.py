"""README.md's "Installing" section against what `meson install --destdir`
writes: every file it names is installed where it says, every installed
file is one it names, and the installed programs run.

  check-readme.py SOURCE_ROOT BUILD_DIR PREFIX LIBDIR BINDIR
"""

import fnmatch
import os
import re
import subprocess
import sys
import tempfile


def section(readme, title):
    m = re.search(r"^## %s\n(.*?)(?=^## |\Z)" % re.escape(title), readme, re.M | re.S)
    if not m:
        sys.exit("README.md has no '## %s' section" % title)
    return m.group(1)


def main(argv):
    root, build, prefix, libdir, bindir = argv
    with open(os.path.join(root, "README.md")) as f:
        text = section(f.read(), "Installing")
    gir = os.path.exists(os.path.join(build, "gst", "usvpose", "GstUsvPose-1.0.typelib"))

    # The README's words for each installed file (paths relative to the
    # prefix; <libdir> as the README writes it). `optional`: built only with
    # gobject-introspection.
    claims = [
        ("`<libdir>/gstreamer-1.0/libgstusvpose.so`", ["<libdir>/gstreamer-1.0/libgstusvpose.so"], False),
        ("`<libdir>/libgstusvposemeta-1.0.so`", ["<libdir>/libgstusvposemeta-1.0.so*"], False),
        ("`include/gstreamer-1.0/gst/usvpose/usvposemeta.h`",
         ["include/gstreamer-1.0/gst/usvpose/usvposemeta.h"], False),
        ("`<libdir>/pkgconfig/gstreamer-usvpose-1.0.pc`",
         ["<libdir>/pkgconfig/gstreamer-usvpose-1.0.pc"], False),
        ("`share/gir-1.0/GstUsvPose-1.0.gir`", ["share/gir-1.0/GstUsvPose-1.0.gir"], True),
        ("`<libdir>/girepository-1.0/GstUsvPose-1.0.typelib`",
         ["<libdir>/girepository-1.0/GstUsvPose-1.0.typelib"], True),
        ("`<bindir>/usvpose-sample`", ["<bindir>/usvpose-sample"], False),
        ("`<bindir>/usvpose-scene`", ["<bindir>/usvpose-scene"], False),
        ("`<bindir>/usvpose-score`", ["<bindir>/usvpose-score"], False),
    ]
    failures = []
    known = {c[0] for c in claims}
    # Every file-like code span in the section is a claim this test checks.
    for span in re.findall(r"`[^`\n]+`", text):
        if re.search(r"\.(so|h|pc|gir|typelib)`$|^`<bindir>/", span) and span not in known:
            failures.append("README names %s, which this test doesn't know" % span)

    with tempfile.TemporaryDirectory() as dest:
        subprocess.run(["meson", "install", "-C", build, "--no-rebuild", "--quiet",
                        "--destdir", dest], check=True, stdout=subprocess.DEVNULL)
        base = dest + prefix
        installed = sorted(os.path.relpath(os.path.join(d, f), base)
                           for d, _, files in os.walk(dest) for f in files)
        print("installed under %s:\n  %s" % (prefix, "\n  ".join(installed)))
        expand = lambda p: p.replace("<libdir>", libdir).replace("<bindir>", bindir)
        patterns = []
        for words, paths, optional in claims:
            if words not in text:
                failures.append("README no longer says %s" % words)
            for p in map(expand, paths):
                patterns.append(p)
                if optional and not gir:
                    continue
                if not fnmatch.filter(installed, p):
                    failures.append("README says %s is installed; it is not (%s)" % (words, p))
        for f in installed:
            if not any(fnmatch.fnmatch(f, p) for p in patterns):
                failures.append("installed but not in README's list: %s" % f)
        for tool in ("usvpose-sample", "usvpose-scene", "usvpose-score"):
            exe = os.path.join(base, bindir, tool)
            if os.path.exists(exe):
                p = subprocess.run([exe, "--help"], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, timeout=30)
                if p.returncode != 0:
                    failures.append("installed %s --help: exit %d" % (tool, p.returncode))
    for f in failures:
        print("FAIL:", f)
    if failures:
        return 1
    print("README's install section matches the %d installed files" % len(installed))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
