#!/bin/bash
# examples/consumer against the installed package only: configure with CMAKE_PREFIX_PATH=PREFIX,
# build, run on the bundled example, and compare its JSON with the installed CLI's; and every
# installed header compiles on its own (it includes what it uses, nothing from the source tree).
#   usage: consumer.sh PACKAGE_TEST_DIR REPO   (PACKAGE_TEST_DIR/prefix: cmake --install's output)
set -eu
dir=$1 repo=$2 prefix=$1/prefix ex=$2/examples/ape
rm -rf "$dir/consumer"
cmake -S "$repo/examples/consumer" -B "$dir/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" > "$dir/consumer.log"
cmake --build "$dir/consumer" >> "$dir/consumer.log" || { cat "$dir/consumer.log"; exit 1; }
"$dir/consumer/vkpose_consumer" "$ex/model.vkpw" "$ex/depth.png" "$ex/camera.json" > "$dir/consumer.json"
"$prefix/bin/vkpose" estimate --model "$ex/model.vkpw" --depth "$ex/depth.png" --camera "$ex/camera.json" > "$dir/cli.json"
cat "$dir/consumer.json"
grep -q '"name": "ape", "found": true' "$dir/consumer.json" || { echo "FAIL: the consumer found no ape"; exit 1; }
diff "$dir/consumer.json" "$dir/cli.json" || { echo "FAIL: the consumer's JSON differs from the CLI's"; exit 1; }
for h in "$prefix"/include/vkpose/*.h; do
  echo "#include <vkpose/$(basename "$h")>" | c++ -std=c++20 -fsyntax-only -x c++ -I"$prefix/include" - ||
    { echo "FAIL: <vkpose/$(basename "$h")> does not compile on its own"; exit 1; }
done
echo "consumer: ok ($(ls "$prefix"/include/vkpose/*.h | wc -l) headers compile alone)"
