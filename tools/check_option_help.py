#!/usr/bin/env python3
"""Fails when an option's help string in src/ is not one line, or a numeric option's help does not
end with its unit in brackets ("[um^2/us]", "[-]" for a pure number), as -help prints it."""
import glob
import re
import sys

CALL = re.compile(r'PetscOptions(Real|Int|Bool|String|EList|Enum|RealArray|IntArray|StringArray|'
                  r'BoolArray|Scalar)\s*\(\s*"(-[^"]+)"\s*,\s*((?:"(?:[^"\\]|\\.)*"\s*)+)', re.S)
BY_NAME = re.compile(r'OptionsEnumByName\s*\(\s*PetscOptionsObject\s*,\s*"(-[^"]+)"\s*,\s*'
                     r'((?:"(?:[^"\\]|\\.)*"\s*)+)', re.S)
NUMERIC = {'Real', 'Int', 'RealArray', 'IntArray', 'Scalar'}
MAX_HELP = 110  # one line of -help beside the option's name and value

def literal(text):
    return ''.join(re.findall(r'"((?:[^"\\]|\\.)*)"', text))

def main():
    bad, count, numeric = [], 0, 0
    for path in sorted(glob.glob('src/**/*.cpp', recursive=True)):
        src = open(path).read()
        calls = [(m.group(1), m.group(2), literal(m.group(3))) for m in CALL.finditer(src)]
        calls += [('Enum', m.group(1), literal(m.group(2))) for m in BY_NAME.finditer(src)]
        for kind, name, text in calls:
            count += 1
            if len(text) > MAX_HELP:
                bad.append(f'{path}: {name}: help of {len(text)} characters (at most {MAX_HELP})')
            if kind in NUMERIC:
                numeric += 1
                if not re.search(r'\[[^\]]+\]$', text):
                    bad.append(f'{path}: {name}: help does not end with its unit in brackets')
    if count < 50:  # the pattern stopped matching the calls: the check would pass on nothing
        bad.append(f'only {count} option calls found in src/: the pattern no longer matches')
    for b in bad:
        print(b)
    if bad:
        return 1
    print(f'PASS: {count} options, each help one line; the {numeric} numeric ones end with a unit')
    return 0

if __name__ == '__main__':
    sys.exit(main())
