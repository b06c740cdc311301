#!/usr/bin/env bash
# Regenerates the README gallery: renders every example scene to docs/gallery/NAME.png.
#   bash tools/gallery.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
mkdir -p docs/gallery
for scene in scenes/*.ron scenes/legacy/scene3.nic scenes/legacy/pyramid.nic scenes/legacy/obj.nic; do
    name=$(basename "${scene%.*}")
    [ "$name" = "spheres-only" ] && continue
    case "$scene" in scenes/legacy/*) name="legacy-$name" ;; esac
    echo "rendering $scene"
    ./target/release/raystage render "$scene" -o "docs/gallery/$name.png" -q
done
# The path-traced Mitsuba scenes, at 256 samples per pixel.
for scene in scenes/pbr/*.xml; do
    name="pbr-$(basename "${scene%.*}")"
    echo "rendering $scene"
    ./target/release/raystage render "$scene" -D spp=256 -o "docs/gallery/$name.png" -q
done
