test('install', find_program('check-install.sh'),
  args : [meson.project_build_root(), get_option('prefix'), get_option('libdir')],
  suite : 'install',
  timeout : 120,
  is_parallel : false)

# Every claim of README.md's "Installing" section against the files that
# meson install --destdir writes, and nothing installed that it leaves out.
test('install-readme', find_program('/usr/bin/python3', 'python3'),
  args : [files('check-readme.py'), meson.project_source_root(), meson.project_build_root(),
          get_option('prefix'), get_option('libdir'), get_option('bindir')],
  suite : 'install',
  timeout : 120,
  is_parallel : false)
