"""Reads a JUnit XML report with `junitparser` (from PyPI) and prints its cases as JSON:
name, result ("passed", "failure", "error") and the failure's message and text.

Usage: python3 check_junit.py REPORT.xml
"""
import json
import sys

from junitparser import Error, Failure, JUnitXml

xml = JUnitXml.fromfile(sys.argv[1])
cases = []
for suite in xml:
    for case in suite:
        entry = {"suite": suite.name, "name": case.name, "time": case.time, "result": "passed"}
        for r in case.result:
            if isinstance(r, Failure):
                entry.update(result="failure", message=r.message, text=r.text)
            elif isinstance(r, Error):
                entry.update(result="error", message=r.message)
        cases.append(entry)
print(json.dumps({"tests": xml.tests, "failures": xml.failures, "errors": xml.errors, "cases": cases}))
