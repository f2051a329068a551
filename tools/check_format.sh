#!/usr/bin/env bash
# Fails (listing the files) when a C++ source of the tree is not as clang-format (.clang-format,
# 100 columns) would write it (fix with: clang-format -i FILE...), when a source is over 700 lines,
# when a layer includes from a layer above it (tools/check_layers.py), or when an option's help is
# not one line ending with its unit (tools/check_option_help.py).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
command -v clang-format > /dev/null || { echo "clang-format is not installed (tools/setup.sh installs it)"; exit 1; }
mapfile -t files < <(find src include tests -name '*.cpp' -o -name '*.hpp' | sort)
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" > /dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "not clang-formatted (${#bad[@]} of ${#files[@]}): ${bad[*]}"
  exit 1
fi
long=$(find src include -name "*.cpp" -o -name "*.hpp" | xargs wc -l | awk '$2 != "total" && $1 > 700 {print $2 " (" $1 " lines)"}')
if [ -n "$long" ]; then echo "files over 700 lines: $long"; exit 1; fi
echo "PASS: ${#files[@]} files clang-formatted, none in src/ or include/ over 700 lines"
/usr/bin/env python3 tools/check_layers.py
/usr/bin/env python3 tools/check_option_help.py
