#!/usr/bin/env bash
# The .clang-format is applied: every tracked C++ file is as clang-format leaves it.
#   format_check.sh SOURCE_DIR
set -u
cd "$1" || exit 2
command -v clang-format >/dev/null || { echo "clang-format is not installed (scripts/setup.sh test installs it)" >&2; exit 1; }
mapfile -t files < <(git ls-files '*.cpp' '*.h')
((${#files[@]} > 0)) || { echo "no C++ files found (not a git checkout?)" >&2; exit 1; }
bad=()
for f in "${files[@]}"; do clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f"); done
((${#bad[@]} == 0)) || { echo "not formatted (clang-format -i ${bad[*]})" >&2; exit 1; }
echo "${#files[@]} files formatted"
