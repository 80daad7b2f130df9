#!/bin/bash
# The repository needs nothing outside itself: no tracked source, script or build file names a
# path above the checkout (the data tests need lives under tests/data), and every file listed in
# tests/data/SHA256SUMS is present and intact.
#   usage: self_contained.sh REPO
set -eu
cd "$1"
if git ls-files -z -- '*.cpp' '*.h' '*.py' '*.sh' '*.cmake' '*.txt' '*.comp' '*.glsl' ':!tests/data/**' ':!tests/cli/self_contained.sh' \
    | xargs -0 grep -nE '\.\./shared|/work/shared|\.\./\.\./\.\.' ; then
  echo "self_contained: the files above read outside the repository" >&2
  exit 1
fi
(cd tests/data && sha256sum --quiet -c SHA256SUMS)
echo "self_contained: ok"
