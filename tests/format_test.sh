#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# The tree stays as .clang-format lays it out. Checked with the clang-format
# the style was applied with (Debian 12's 14); skipped with another or none.
# Monado's parser in tests/support/monado_solarxr/ stays as Monado wrote it.
# Usage: format_test.sh SOURCE_DIR
set -eu
cd "$1"
command -v clang-format >/dev/null || { echo "clang-format not installed"; exit 77; }
clang-format --version | grep -q 'version 14\.' || { echo "not clang-format 14: $(clang-format --version)"; exit 77; }
command -v git >/dev/null && [ -d .git ] || { echo "not a git checkout"; exit 77; }
git ls-files '*.cpp' '*.hpp' '*.h' '*.c' | grep -v -e '/corpus/' -e '/monado_solarxr/' | xargs clang-format --dry-run -Werror
echo "every source file is formatted"
