"""docs/element.md checked against `gst-inspect-1.0 usvpose` of the build.

- the pad formats listed under "Pads" are the pad templates' formats;
- the properties table names exactly the element's own properties (not
  the inherited name, parent and qos), and for each its type, range and
  default as gst-inspect prints them: integer ranges and defaults, boolean
  defaults, enum and flags values in order, the roi array and the pose-log
  string;
- double ranges (open or closed bounds as numbers) and NaN defaults;
- "all properties except pose-log (and the read-only last-message) may be
  changed while playing": the flags gst-inspect prints say the same.
"""

import os
import re

from common import BUILD, ROOT, check, done, env, fail, run, show

INHERITED = {"name", "parent", "qos"}


def inspect():
    p = run(["gst-inspect-1.0", "usvpose"], timeout=60,
            env=env(GST_PLUGIN_PATH=os.path.join(BUILD, "gst")))
    if p.returncode != 0:
        show(p)
        fail("gst-inspect-1.0 usvpose failed")
    text = p.out
    props = {}
    section = text.split("Element Properties:", 1)[1]
    current = None
    for line in section.splitlines():
        m = re.match(r"^  ([a-z][a-z0-9-]*)\s+: ", line)
        if m:
            current = {"lines": []}
            props[m.group(1)] = current
        elif current is not None and line.strip():
            current["lines"].append(line.strip())
    formats = re.findall(r"format: \{ (.*?) \}", text)
    return props, formats, text


def doc_table(md):
    rows = {}
    section = md.split("## Properties", 1)[1].split("\n## ", 1)[0]
    for line in section.splitlines():
        m = re.match(r"^\| `([a-z][a-z0-9-]*)` \| (.*?) \| (.*?) \| (.*) \|$", line)
        if m:
            rows[m.group(1)] = {"type": m.group(2), "default": m.group(3), "meaning": m.group(4)}
    return rows, section


def ticks(text):
    return re.findall(r"`([^`]*)`", text)


def main():
    props, formats, text = inspect()
    with open(os.path.join(ROOT, "docs", "element.md")) as f:
        md = f.read()
    rows, section = doc_table(md)

    pads = md.split("## Pads", 1)[1].split("\n## ", 1)[0]
    doc_formats = []
    for t in ticks(pads):  # in order, once each (the text names some twice)
        if re.fullmatch(r"[A-Za-z0-9]+", t) and t != "videoconvert" and t not in doc_formats:
            doc_formats.append(t)
    template = [f.replace("(string)", "") for f in formats[0].split(", ")] if formats else []
    check(len(formats) == 2 and formats[0] == formats[1] and doc_formats == template,
          "Pads: the formats %s are the templates'" % doc_formats)

    own = sorted(set(props) - INHERITED)
    check(sorted(rows) == own, "the table lists exactly the element's properties: %s" % own)

    for name in own:
        info = " ".join(props[name]["lines"])
        row = rows[name]
        t, d = row["type"], row["default"]
        m = re.search(r"Integer\. Range: (-?\d+) - (-?\d+) Default: (-?\d+)", info)
        if m:
            lo, hi, default = m.groups()
            check(re.search(r"\b%s\s*[–-]\s*%s\b" % (lo, hi), t) is not None and d == default,
                  "%s: integer %s–%s, default %s" % (name, lo, hi, default))
            continue
        m = re.search(r"Double\. Range:\s*(\S+)\s*-\s*(\S+)\s*Default:\s*(\S+)", info)
        if m:
            lo, hi, default = (float(g) for g in m.groups())
            # the table: "degrees, [0, 90)" (the bounds, open or closed, as
            # numbers) and the default "NaN (unknown)"
            r = re.search(r"[\[(](-?[\d.]+), (-?[\d.]+)[\])]", t)
            check(r is not None and float(r.group(1)) == lo and float(r.group(2)) == hi
                  and default != default and d.startswith("NaN"),
                  "%s: double %g–%g, default NaN" % (name, lo, hi))
            continue
        m = re.search(r"Boolean\. Default: (true|false)", info)
        if m:
            check(t.startswith("boolean") and d == "`%s`" % m.group(1),
                  "%s: boolean, default %s" % (name, m.group(1)))
            continue
        m = re.search(r'Enum "\w+" Default: \d+, "([^"]+)"', info)
        if m:
            nicks = re.findall(r"\(\d+\): ([a-z-]+)\s+-", info)
            check(ticks(t) == nicks and d == "`%s`" % m.group(1),
                  "%s: enum %s, default %s" % (name, nicks, m.group(1)))
            continue
        m = re.search(r'Flags "\w+" Default: 0x[0-9a-f]+, "([^"]*)"', info)
        if m:
            nicks = re.findall(r"\(0x[0-9a-f]+\): ([a-z-]+)\s+-", info)
            documented = ticks(t)[0].split("+") if ticks(t) else []
            default = set(m.group(1).split("+")) if m.group(1) else set()
            check(documented == nicks and (d == "all") == (default == set(nicks)),
                  "%s: flags %s, default %s" % (name, nicks, d))
            continue
        if "GstValueArray" in info:
            m = re.search(r'Default: "(.*?)"', info)
            check(m is not None and t.startswith("array") and
                  ticks(d)[:1] == [m.group(1).replace(" ", "")],
                  "%s: array, default %s" % (name, d))
            continue
        m = re.search(r"String\. Default: (null|\"[^\"]*\")", info)
        if m:
            check(m.group(1) == "null" and d == "none", "%s: string, no default (none)" % name)
            continue
        fail("%s: gst-inspect shows a type this test does not know: %s" % (name, info))

    for name in own:
        flags = next((line for line in props[name]["lines"] if line.startswith("flags:")), "")
        if name == "pose-log":
            check("changeable only in NULL or READY state" in flags,
                  "pose-log: settable in NULL or READY only")
        elif name == "last-message":
            check("readable" in flags and "writable" not in flags, "last-message: read-only")
        elif "changeable in NULL, READY, PAUSED or PLAYING state" not in flags:
            fail("%s: not changeable while playing (%s), but the doc says so" % (name, flags))
    check(True, "every other property is changeable while playing, as documented")
    done()


if __name__ == "__main__":
    main()
