#!/usr/bin/env bash
# Renders an SVG (e.g. from `rotclean diff --svg`) to a PNG with headless Chromium, to check that
# a browser draws it. Installs Debian's `chromium` package first when it is missing.
#
#   tools/svg_screenshot.sh picture.svg [out.png] [WIDTHxHEIGHT]
#
# The window defaults to the SVG's own width and height (1200x900 when they cannot be read).
set -euo pipefail
if [ $# -lt 1 ] || [ ! -f "$1" ]; then
  echo "usage: $0 FILE.svg [OUT.png] [WIDTHxHEIGHT]" >&2
  exit 2
fi
svg=$(realpath "$1")
out=$(realpath -m "${2:-${1%.svg}.png}")

if ! command -v chromium >/dev/null 2>&1; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq chromium
fi

size=${3:-}
if [ -z "$size" ]; then
  w=$(grep -o -m1 "<svg[^>]*width=['\"][0-9]*" "$svg" | grep -o "[0-9]*$" || true)
  h=$(grep -o -m1 "<svg[^>]*height=['\"][0-9]*" "$svg" | grep -o "[0-9]*$" || true)
  size="${w:-1200}x${h:-900}"
fi

profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --hide-scrollbars --user-data-dir="$profile" --screenshot="$out" \
  --window-size="${size/x/,}" "file://$svg" >/dev/null 2>&1
[ -s "$out" ] || { echo "$0: chromium wrote no screenshot for $svg" >&2; exit 1; }
echo "$out"
