#!/usr/bin/env bash
# expect_fail.sh REGEX COMMAND...: passes when COMMAND exits non-zero, its output matches REGEX,
# holds no sanitizer report and no PETSc traceback, and the error takes at most 6 lines (the lines a
# run printed before it failed are not counted: those after the first "spamguv: error:").
regex="$1"; shift
out="$("$@" 2>&1)"; rc=$?
if grep -Eq -- 'ERROR: (Address|Leak)Sanitizer|runtime error: ' <<<"$out"; then echo "sanitizer report:"; echo "$out"; exit 1; fi
if [ $rc -eq 0 ]; then echo "expected a non-zero exit, got 0"; echo "$out"; exit 1; fi
if ! grep -Eq -- "$regex" <<<"$out"; then echo "exit $rc but output lacks /$regex/:"; echo "$out"; exit 1; fi
if [ -z "$SPAMGUV_TRACEBACK_OK" ] && grep -q -- 'PETSC ERROR' <<<"$out"; then echo "a PETSc traceback instead of one message:"; echo "$out"; exit 1; fi
lines=$(sed -n '/spamguv: error:/,$p' <<<"$out" | wc -l)
if [ "$lines" -gt 6 ]; then echo "the error took $lines lines (at most 6):"; echo "$out"; exit 1; fi
echo "exit $rc with the expected message"
