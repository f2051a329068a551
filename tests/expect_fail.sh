#!/usr/bin/env bash
# expect_fail.sh REGEX COMMAND...: passes when COMMAND exits non-zero and its output matches REGEX
# (and holds no sanitizer report).
regex="$1"; shift
out="$("$@" 2>&1)"; rc=$?
if grep -Eq -- 'ERROR: (Address|Leak)Sanitizer|runtime error: ' <<<"$out"; then echo "sanitizer report:"; echo "$out"; exit 1; fi
if [ $rc -eq 0 ]; then echo "expected a non-zero exit, got 0"; echo "$out"; exit 1; fi
if ! grep -Eq -- "$regex" <<<"$out"; then echo "exit $rc but output lacks /$regex/:"; echo "$out"; exit 1; fi
echo "exit $rc with the expected message"
