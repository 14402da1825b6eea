#!/bin/bash
# Issue 10's table (CPU against llvmpipe, each ratio from one run), every chain on the
# teapot and the 6k torus at 1080p and 512x512, and 1- against 2-thread frame times (three
# alternating pairs per case, as single runs on a shared machine vary up to 1.5x).
# Usage: bash scripts/bench_table.sh > table.txt   (needs the GL path: llvmpipe)
X=${CROSSHATCH:-build/apps/crosshatch}  # run from the repository root after a build
G="--backend both --gl-device software --threads 2"
for size in 1920x1080 512x512; do
  echo "### torus:60x50 --all $size"; $X bench torus:60x50 --all --size $size --frames 8 $G 2>&1 | grep -E '^  '
  echo "### teapot --all $size"; $X bench teapot --all --size $size --frames 8 $G 2>&1 | grep -E '^  '
  echo "### torus:60x50 toon+outlines+sobel $size"; $X bench torus:60x50 --filter toon+outlines+sobel --size $size --frames 8 $G 2>&1 | grep -E '^  [a-z]'
  echo "### torus:250x200 toon $size"; $X bench torus:250x200 --filter toon --size $size --frames 6 $G 2>&1 | grep -E '^  [a-z]'
  echo "### torus:1000x500 toon $size"; $X bench torus:1000x500 --filter toon --size $size --frames 5 $G 2>&1 | grep -E '^  [a-z]'
done
echo "### scaling 1080p, cpu 1 vs 2 threads: three alternating pairs, t1/t2 each, and the median ratio"
for s in "torus:60x50 --filter toon" "torus:60x50 --filter toon+outlines" "torus:60x50 --filter diffuse+sobel" "torus:60x50 --filter diffuse+pixelation" "torus:60x50 --filter toon+outlines+sobel" "torus:250x200 --filter toon" "torus:1000x500 --filter toon"; do
  ratios=""
  for r in 1 2 3; do
    t1=$($X bench $s --size 1920x1080 --frames 6 --threads 1 2>&1 | grep -E '^  [a-z]' | grep -v machine: | awk '{print $3}')
    t2=$($X bench $s --size 1920x1080 --frames 6 --threads 2 2>&1 | grep -E '^  [a-z]' | grep -v machine: | awk '{print $3}')
    ratios="$ratios $t1/$t2=$(awk -v a=$t1 -v b=$t2 'BEGIN {printf "%.2f", a / b}')"
  done
  echo "$s:$ratios median $(echo $ratios | tr ' ' '\n' | cut -d= -f2 | sort -n | sed -n 2p)"
done
