#!/usr/bin/env bash
# Renders every shipped study's figures into one folder, so a reviewer can
# look at all of them at once:
#
#   scripts/gallery.sh [DIR]        # default DIR = out/gallery
#
# Each study runs with the command its kind needs (`taut run` for grid
# studies, `taut simulate` for feedback studies, `taut mintime` for
# minimum-time studies) into DIR/runs/<study>; every PNG it writes is copied
# to DIR/<study>--<file>.png (sub-folders joined by `-`). Set TAUT to use a
# built binary instead of `cargo run --release`.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/out/gallery}"
taut="${TAUT:-cargo run --release --quiet --manifest-path $root/Cargo.toml --}"
mkdir -p "$out/runs"
for study in "$root"/studies/*.toml; do
  name="$(basename "$study" .toml)"
  # network files (no title) live beside the studies
  grep -q '^title' "$study" || continue
  dir="$out/runs/$name"
  rm -rf "$dir"
  if grep -q '^\[controller\]\|^\[feedback\]\|^controller' "$study"; then
    cmd=simulate
  elif grep -q '^\[path\]\|^path\b\|^\[mintime\]' "$study"; then
    cmd=mintime
  else
    cmd=run
  fi
  if ! $taut "$cmd" "$study" --out "$dir" >"$out/runs/$name.log" 2>&1; then
    # the kind guessed wrong: try the others
    ok=0
    for c in run simulate mintime; do
      [ "$c" = "$cmd" ] && continue
      rm -rf "$dir"
      if $taut "$c" "$study" --out "$dir" >"$out/runs/$name.log" 2>&1; then ok=1; cmd=$c; break; fi
    done
    if [ $ok = 0 ]; then echo "$name: failed (see $out/runs/$name.log)" >&2; continue; fi
  fi
  n=0
  while IFS= read -r png; do
    rel="${png#"$dir"/}"
    cp "$png" "$out/$name--${rel//\//-}"
    n=$((n + 1))
  done < <(find "$dir" -name '*.png' | sort)
  echo "$name ($cmd): $n figures"
done
echo "gallery: $out"
