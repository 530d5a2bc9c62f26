#!/bin/sh
# Regenerates every picture in docs/img/ with the robosim commands that docs/pictures.md
# describes. Run from anywhere: sh docs/make-pictures.sh
set -eu
cd "$(dirname "$0")/.."
cargo build --release --quiet
robosim=target/release/robosim
img=docs/img
mkdir -p "$img"
$robosim draw denso_vp6242 --joints 0,0,0,0,0,0 -o "$img/denso-zero.png"
$robosim draw ur5 --scene scripts/cell.scene.toml --points scripts/pick_place.points.toml \
    -o "$img/ur5-cell.png"
$robosim run scripts/pick_place.rhai --log target/pick_place.mcap > /dev/null
$robosim plot target/pick_place.mcap --what joints -o "$img/ur5-pick-place-joints.png"
$robosim plot target/pick_place.mcap --what path -o "$img/ur5-pick-place-path.png"
$robosim plot target/pick_place.mcap --what tcp -o "$img/ur5-pick-place-tcp.png"
$robosim workspace ur5 -o "$img/ur5-workspace.png"
$robosim workspace planar_3r -o "$img/planar3r-workspace.png"
