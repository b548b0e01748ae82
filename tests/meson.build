# tests/count-tests.py, with which tests/run.sh counts the results against
# tests/expected-tests.txt, on made-up logs.
test('count-tests', find_program('/usr/bin/python3', 'python3'),
  args : [files('test_count_tests.py')],
  suite : 'tests',
  timeout : 30)

subdir('synth')
subdir('core')
subdir('sample')
subdir('check')
subdir('install')
subdir('bench')
subdir('reliability')
subdir('fuzz')
subdir('pipelines')
