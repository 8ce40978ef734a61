#!/usr/bin/env python3
"""Independent check of the JUnit XML `wec regress --junit FILE` writes (tests/cli_regress.rs).

Reads the file with the standard library's xml.etree (and, when installed, junitparser) and
checks what CI tools read: <testsuites>/<testsuite> with integer `tests` and `failures`
attributes that match the <testcase> elements and their <failure> children, a name and a
classname on every testcase, a message on every failure.

usage: junit_check.py FILE TESTS FAILURES [FAILING_TESTCASE_NAME...]
"""

import sys
import xml.etree.ElementTree as ET


def fail(msg):
    print(f"junit_check: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) < 4:
        fail(__doc__)
    path, tests, failures = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    failing = set(sys.argv[4:])
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
    if root.tag not in ("testsuites", "testsuite") or not suites:
        fail(f"expected <testsuites> with <testsuite> elements, got <{root.tag}>")
    cases, failed = 0, set()
    for suite in suites:
        for attr in ("name", "tests", "failures"):
            if attr not in suite.attrib:
                fail(f"<testsuite> has no {attr} attribute")
        found = suite.findall("testcase")
        n_fail = [c for c in found if c.find("failure") is not None]
        if int(suite.get("tests")) != len(found):
            fail(f"tests={suite.get('tests')} but the suite has {len(found)} testcases")
        if int(suite.get("failures")) != len(n_fail):
            fail(f"failures={suite.get('failures')} but {len(n_fail)} testcases have <failure>")
        for c in found:
            if not c.get("name") or not c.get("classname"):
                fail("a <testcase> without name or classname")
            f = c.find("failure")
            if f is not None:
                if not f.get("message"):
                    fail(f"the <failure> of {c.get('name')} has no message")
                failed.add(c.get("name"))
        cases += len(found)
    if root.tag == "testsuites" and root.get("tests") not in (None, str(cases)):
        fail(f"<testsuites tests={root.get('tests')}> but {cases} testcases")
    if cases != tests:
        fail(f"expected {tests} testcases, found {cases}")
    if len(failed) != failures:
        fail(f"expected {failures} failed testcases, found {len(failed)}: {sorted(failed)}")
    if failing and not failing <= failed:
        fail(f"expected {sorted(failing)} among the failures {sorted(failed)}")
    try:
        from junitparser import JUnitXml  # optional second reader
    except ImportError:
        pass
    else:
        xml = JUnitXml.fromfile(path)
        n = sum(1 for suite in xml for _ in suite)
        if n != tests:
            fail(f"junitparser reads {n} testcases, expected {tests}")
    print(f"junit_check: {cases} testcases, {len(failed)} failed: ok")


main()
