#!/bin/bash
# Dependencies point one way, engine <- models <- src (docs/ARCHITECTURE.md): engine/ includes
# nothing from models/ or src/, models/ nothing from src/; the CLI (src/cli/, src/main.cpp) and
# the Python module include only the public headers <vkpose/...> and the CLI's own files.
# usage: layering.sh REPO
set -u
cd "$1"
bad=0
check() {  # check DIR PATTERN: no #include "PATTERN..." in DIR
  if grep -rnE "#include \"($2)/" "$1" --include='*.h' --include='*.cpp'; then
    echo "layering: $1/ must not include $2/ (above)" >&2
    bad=1
  fi
}
check engine 'models|src'
check models 'src'
if grep -nE '#include "' src/main.cpp src/cli/*.h src/cli/*.cpp src/python/*.cpp | grep -vE '#include "src/cli/'; then
  echo "layering: the CLI and the Python module must include only <vkpose/...> and src/cli/ (above)" >&2
  bad=1
fi
[ $bad -eq 0 ] && echo "layering: ok"
exit $bad
