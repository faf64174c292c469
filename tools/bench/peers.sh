#!/usr/bin/env bash
# Speed against the peers, as a user sees it: whole-process wall time and peak RSS (best of N
# runs, /usr/bin/time -f "%e %M") of
#   default   rotclean clean IN -o OUT                      (reduce + quantize, the default)
#   lossless  rotclean clean IN -o OUT --no-reduce --quantize float
#   loadsave  rotclean_gen --roundtrip IN OUT               (the library's plain load + write)
#   gltfpack  gltfpack -i IN -o OUT                         (native, Debian package 'gltfpack')
#   gt        gltf-transform resample IN OUT                (npm @gltf-transform/cli, tools/peers)
#   jobs1/2   rotclean clean IN -o OUT --jobs 1 / --jobs 2  (only when `clean --help` has --jobs)
# on generated clips (rotclean_gen: 60 joints, 120 Hz, 10 s / 60 s / 600 s), every testdata/ rig,
# and ../shared/rigs/BrainStem/BrainStem.glb and ../shared/mocap/pirouette.glb when present.
# Then the ratios issue 10's targets are stated in. Nothing here is a test; run it by hand.
#
#   tools/bench/peers.sh [--quick] [--runs N] [--timeout SEC] [--build DIR] [--work DIR]
#     --quick      skip the 600 s clip (its default clean is the slow row)
#     --runs N     best of N runs (default 3)
#     --timeout S  per command run (default 900); a run that exceeds it is reported "timeout"
set -uo pipefail

here=$(cd "$(dirname "$0")/../.." && pwd)
build="$here/build"
work="${TMPDIR:-/tmp}/rotclean-peers"
runs=3
timeout_s=900
quick=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1 ;;
    --runs) runs="$2"; shift ;;
    --timeout) timeout_s="$2"; shift ;;
    --build) build="$2"; shift ;;
    --work) work="$2"; shift ;;
    -h|--help) sed -n '2,17p' "$0" | cut -c3-; exit 0 ;;
    *) echo "peers.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

rotclean="$build/rotclean"
gen="$build/rotclean_gen"
for b in "$rotclean" "$gen"; do
  [[ -x "$b" ]] || { echo "peers.sh: $b is missing: cmake --build build --target rotclean_cli rotclean_gen" >&2; exit 2; }
done
if [[ ! -x /usr/bin/time ]]; then
  echo "peers.sh: installing Debian 'time' for /usr/bin/time" >&2
  apt-get install -y time >/dev/null || { echo "peers.sh: apt-get install time" >&2; exit 2; }
fi
# Native gltfpack only: tools/peers/node_modules also has the npm (WASM) build, not this one.
gltfpack=/usr/bin/gltfpack
if [[ ! -x $gltfpack ]]; then
  echo "peers.sh: installing Debian 'gltfpack'" >&2
  apt-get install -y gltfpack >/dev/null 2>&1 || echo "peers.sh: no native gltfpack (apt-get install gltfpack); its rows are skipped" >&2
fi
gt="$here/tools/peers/node_modules/.bin/gltf-transform"
if [[ ! -x $gt ]]; then
  npm ci --prefix "$here/tools/peers" --no-audit --no-fund >/dev/null 2>&1 ||
    echo "peers.sh: no gltf-transform (npm ci --prefix tools/peers); its rows are skipped" >&2
fi
has_jobs=0
"$rotclean" clean --help 2>/dev/null | grep -q -- '--jobs' && has_jobs=1

mkdir -p "$work/in" "$work/out"
inputs=()
for s in 10 60 600; do
  [[ $s == 600 && $quick == 1 ]] && continue
  f="$work/in/gen${s}s.glb"
  [[ -s $f ]] || "$gen" --joints 60 --rate 120 --seconds "$s" --seed 1 -o "$f" >/dev/null || exit 1
  inputs+=("$f")
done
while IFS= read -r f; do inputs+=("$f"); done < <(find "$here/testdata" -name '*.glb' -o -name '*.gltf' | grep -v '/peers/' | sort)
for f in "$here/../shared/rigs/BrainStem/BrainStem.glb" "$here/../shared/mocap/pirouette.glb"; do
  [[ -f $f ]] && inputs+=("$(cd "$(dirname "$f")" && pwd)/$(basename "$f")")
done

# time_cmd OUTEXT CMD...: best wall time and the peak RSS (MB) of N runs, or "timeout" / "fail".
time_cmd() {
  local best="" rss=0 i line t m rc
  for ((i = 0; i < runs; i++)); do
    rm -rf "$work/out/"*
    local t0 t1
    t0=$(date +%s%N)
    /usr/bin/time -f "%e %M" -o "$work/time.txt" timeout "$timeout_s" "$@" >/dev/null 2>"$work/err.txt"
    rc=$?
    t1=$(date +%s%N)
    [[ $rc == 124 ]] && { echo "timeout"; return; }
    [[ $rc != 0 ]] && { echo "fail"; return; }
    # Wall time from the shell's clock (ms resolution; time's %e has 10 ms), peak RSS from time.
    line=$(tail -n 1 "$work/time.txt"); m=${line#* }
    t=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.3f", (b - a) / 1e9}')
    if [[ -z $best ]] || awk -v a="$t" -v b="$best" 'BEGIN{exit !(a<b)}'; then best=$t; fi
    (( m > rss )) && rss=$m
  done
  echo "$best $((rss / 1024))"
}

# Keys of rotation channels, for the time-per-key row.
rot_keys() {
  "$rotclean" info "$1" --json 2>/dev/null | node -e 'let s = "";
    process.stdin.on("data", (d) => (s += d)).on("end", () => { let n = 0;
      try { for (const a of JSON.parse(s).animations) for (const c of a.channels)
        if (c.path === "rotation") n += c.keys; } catch (e) {} console.log(n); });'
}

declare -A T R
cols=(default lossless loadsave gltfpack gt)
((has_jobs)) && cols+=(jobs1 jobs2)
for f in "${inputs[@]}"; do
  name=$(basename "$f")
  ext=".${name##*.}"
  out="$work/out/o$ext"
  for c in "${cols[@]}"; do
    case $c in
      default) r=$(time_cmd "$rotclean" clean "$f" -o "$out" --quiet) ;;
      lossless) r=$(time_cmd "$rotclean" clean "$f" -o "$out" --quiet --no-reduce --quantize float) ;;
      loadsave) r=$(time_cmd "$gen" --roundtrip "$f" "$out") ;;
      gltfpack) [[ -x $gltfpack ]] && r=$(time_cmd "$gltfpack" -i "$f" -o "$work/out/o.glb") || r="-" ;;
      gt) [[ -x $gt ]] && r=$(time_cmd "$gt" resample "$f" "$work/out/o.glb") || r="-" ;;
      jobs1) r=$(time_cmd "$rotclean" clean "$f" -o "$out" --quiet --jobs 1) ;;
      jobs2) r=$(time_cmd "$rotclean" clean "$f" -o "$out" --quiet --jobs 2) ;;
    esac
    T[$name,$c]=${r% *}
    [[ $r == *" "* ]] && R[$name,$c]=${r#* } || R[$name,$c]=""
    echo "  $name $c: $r" >&2
  done
  T[$name,bytes]=$(stat -c %s "$f")
  T[$name,mb]=$(awk -v b="${T[$name,bytes]}" 'BEGIN{printf "%.2f", b / 1048576}')
  T[$name,keys]=$(rot_keys "$f")
done

cell() { local t=${T[$1,$2]:-} r=${R[$1,$2]:-}; [[ -n $r ]] && echo "$t s, $r MB" || echo "${t:--}"; }
# ratio A B: A / B to two places, "-" when either is not a number.
ratio() { awk -v a="$1" -v b="$2" 'BEGIN{if (a+0 > 0 && b+0 > 0) printf "%.2f", a / b; else printf "-"}'; }

echo
echo "| input | MB | rotation keys | default | lossless | load+save | gltfpack | gltf-transform resample |"
echo "|---|---|---|---|---|---|---|---|"
for f in "${inputs[@]}"; do
  n=$(basename "$f")
  echo "| $n | ${T[$n,mb]} | ${T[$n,keys]} | $(cell "$n" default) | $(cell "$n" lossless) | $(cell "$n" loadsave) | $(cell "$n" gltfpack) | $(cell "$n" gt) |"
done
echo
echo "| input | default / gltfpack | gt / default (speedup) | lossless / load+save | lossless / gltfpack | peak RSS / input (default, lossless) |$(((has_jobs)) && echo " jobs 1 / jobs 2 |")"
echo "|---|---|---|---|---|---|$(((has_jobs)) && echo "---|")"
for f in "${inputs[@]}"; do
  n=$(basename "$f")
  row="| $n | $(ratio "${T[$n,default]}" "${T[$n,gltfpack]}") | $(ratio "${T[$n,gt]}" "${T[$n,default]}")"
  row+=" | $(ratio "${T[$n,lossless]}" "${T[$n,loadsave]}") | $(ratio "${T[$n,lossless]}" "${T[$n,gltfpack]}")"
  row+=" | $(ratio "${R[$n,default]:-}" "$(awk -v b="${T[$n,bytes]}" 'BEGIN{print b / 1048576}')")"
  row+=", $(ratio "${R[$n,lossless]:-}" "$(awk -v b="${T[$n,bytes]}" 'BEGIN{print b / 1048576}')") |"
  ((has_jobs)) && row+=" $(ratio "${T[$n,jobs1]}" "${T[$n,jobs2]}") |"
  echo "$row"
done
echo
per_key() { awk -v t="${T[$1,default]:-}" -v k="${T[$1,keys]:-}" 'BEGIN{if (t+0 > 0 && k+0 > 0) printf "%.3g", t / k * 1e6; else printf "-"}'; }
p60=$(per_key gen60s.glb)
if ((quick)); then
  echo "time per key (default clean): 60 s clip ${p60} us; 600 s clip skipped (--quick)"
else
  p600=$(per_key gen600s.glb)
  echo "time per key (default clean): 60 s clip ${p60} us, 600 s clip ${p600} us, 600 s / 60 s = $(ratio "$p600" "$p60")"
fi
echo "(best of $runs runs: wall seconds, peak RSS in MB; $(nproc) cores; $("$rotclean" --version 2>/dev/null | head -1); load average $(cut -d' ' -f1-3 /proc/loadavg))"
