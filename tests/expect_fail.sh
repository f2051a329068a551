#!/usr/bin/env bash
# expect_fail.sh REGEX COMMAND...: passes when COMMAND exits non-zero and its output matches REGEX.
regex="$1"; shift
out="$("$@" 2>&1)"; rc=$?
if [ $rc -eq 0 ]; then echo "expected a non-zero exit, got 0"; echo "$out"; exit 1; fi
if ! grep -Eq -- "$regex" <<<"$out"; then echo "exit $rc but output lacks /$regex/:"; echo "$out"; exit 1; fi
echo "exit $rc with the expected message"
