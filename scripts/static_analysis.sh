#!/usr/bin/env bash
# Static analysis of core/ and hal/ (issue 7, item 5): clang-tidy 14 with the top-level
# .clang-tidy, and cppcheck (warning, performance, portability). Any finding fails.
#
#   clang-tidy  every core/ and hal/ translation unit of <build>/compile_commands.json (host),
#               plus hal/boards/* from a configure-only cortex-m7 tree (arm-none-eabi flags and
#               newlib headers), in parallel; headers: see HeaderFilterRegex in .clang-tidy.
#   cppcheck    the same host units (64-bit), and the cortex-m7 units of core/ and hal/ with
#               --platform=unix32 (the 32-bit target). Eigen and system headers are not analysed.
#
# A deviation is documented where it is: `// NOLINT(check): reason` on the line (clang-tidy),
# `// cppcheck-suppress id` with a reason (cppcheck, --inline-suppr), or .clang-tidy itself.
#
# Usage: bash scripts/static_analysis.sh [BUILD_DIR]   (default build/host; configured if needed)
# Environment: VMNAV_SA_JOBS (default: nproc), VMNAV_SA_SKIP_BOARDS=1 (no arm-none-eabi: skip
#   hal/boards, said in the summary), VMNAV_SA_ONLY=REGEX (only the units whose path matches:
#   a quick local re-check; the summary then says so). Outputs: BUILD_DIR/static_analysis/. Exit: 0 clean, 1 findings
#   or a tool failure, 2 usage / missing tool / no unit to analyse (VMNAV_SA_ONLY matching nothing).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
build="$(realpath -m "${1:-build/host}")"
jobs="${VMNAV_SA_JOBS:-$(nproc)}"
out="$build/static_analysis"
start=$(date +%s)

tidy=""
for t in clang-tidy-14 clang-tidy; do
  if command -v "$t" >/dev/null; then tidy="$t"; break; fi
done
for need in "$tidy" cppcheck python3; do
  if [ -z "$need" ] || ! command -v "$need" >/dev/null; then
    echo "[static] missing tool: ${need:-clang-tidy} (scripts/deps.sh installs clang-tidy cppcheck)" >&2
    exit 2
  fi
done

if [ ! -f "$build/compile_commands.json" ]; then
  echo "[static] $build/compile_commands.json missing: configuring the host preset"
  cmake --preset host -B "$build" >/dev/null
fi
rm -rf "$out/tidy" "$out/host" "$out/m7-units" && mkdir -p "$out/tidy" "$out/host" "$out/m7-units"

# The cortex-m7 units (hal/boards/* only exist there): configure only, no build (~2 s).
boards=1
if [ "${VMNAV_SA_SKIP_BOARDS:-0}" = 1 ]; then
  boards=0
elif ! command -v arm-none-eabi-g++ >/dev/null; then
  echo "[static] arm-none-eabi-g++ missing (scripts/deps.sh installs it; VMNAV_SA_SKIP_BOARDS=1 skips hal/boards)" >&2
  exit 2
fi
if [ "$boards" = 1 ]; then
  cmake --preset cortex-m7 -B "$out/m7" >"$out/m7-configure.log" 2>&1 ||
    { echo "[static] configuring cortex-m7 failed: $out/m7-configure.log" >&2; exit 1; }
fi

# Filtered compile databases: the core/ and hal/ units only (tests/, sim_hal/, toolchain/ out).
python3 - "$root" "$build/compile_commands.json" "$out/host/compile_commands.json" "$out/m7/compile_commands.json" \
  "$out/m7-units/compile_commands.json" "$boards" <<'EOF'
import json, os, re, sys
root, host_in, host_out, m7_in, m7_out, boards = sys.argv[1:]
mine = re.compile(re.escape(root) + r'/(core|hal)/')
only = re.compile(os.environ.get('VMNAV_SA_ONLY', ''))
def ours(e):
    return mine.match(e['file']) and only.search(e['file'])
units = [e for e in json.load(open(host_in)) if ours(e)]
json.dump(units, open(host_out, 'w'), indent=1)
if boards == '1':
    units = [e for e in json.load(open(m7_in)) if ours(e)]
    json.dump(units, open(m7_out, 'w'), indent=1)
EOF
list_files() { python3 -c 'import json,sys; print("\n".join(e["file"] for e in json.load(open(sys.argv[1])) if sys.argv[2] in e["file"]))' "$@"; }
list_files "$out/host/compile_commands.json" / >"$out/host/files.txt"
: >"$out/m7-units/boards.txt"
board_args=()
[ "$boards" = 1 ] && list_files "$out/m7-units/compile_commands.json" /hal/boards/ >"$out/m7-units/boards.txt"
n_host=$(grep -c . "$out/host/files.txt" || true)
if [ "$n_host" -eq 0 ]; then
  # Nothing to analyse is not a clean result (a VMNAV_SA_ONLY typo, or an empty compile database).
  echo "[static] no core/ or hal/ unit in $build/compile_commands.json${VMNAV_SA_ONLY:+ matches VMNAV_SA_ONLY=$VMNAV_SA_ONLY}" >&2
  exit 2
fi
n_boards=$(grep -c . "$out/m7-units/boards.txt" || true)
if [ "$n_boards" -gt 0 ]; then
  # clang needs the target and newlib's headers (not GCC's builtin ones: clang has its own).
  cpu_flags=$(python3 -c 'import json,sys,shlex; c=shlex.split(json.load(open(sys.argv[1]))[0]["command"]); print(" ".join(a for a in c if a.startswith(("-mcpu","-mthumb","-mfpu","-mfloat-abi"))))' \
    "$out/m7-units/compile_commands.json")
  board_args=(--extra-arg-before=--target=arm-none-eabi)
  while read -r d; do
    d=$(realpath -m "$d")
    case "$d" in */lib/gcc/arm-none-eabi/*) ;; *) board_args+=("--extra-arg-before=-isystem$d") ;; esac
  done < <(echo | arm-none-eabi-g++ $cpu_flags -xc++ -E -v - 2>&1 |
           sed -n '/#include <...> search starts here/,/End of search list/{/^ /p}')
fi
echo "[static] clang-tidy ($($tidy --version | grep -o 'version [0-9.]*')): $n_host host units + $n_boards board units, $jobs jobs"

# clang-tidy, one process per unit; logs in $out/tidy/<n>.log, exit code in <n>.rc.
run_tidy() {  # db_dir tag file [extra args...]
  local db="$1" tag="$2" f="$3"; shift 3
  local log="$out/tidy/$tag-$(echo "$f" | md5sum | cut -c1-12)"
  set +e
  "$tidy" -p "$db" --quiet "$@" "$f" >"$log.log" 2>"$log.err"
  echo $? >"$log.rc"
  echo "$f" >"$log.file"
}
export -f run_tidy
export tidy out
xargs -P "$jobs" -I{} bash -c 'run_tidy "$1" host "$2"' _ "$out/host" {} <"$out/host/files.txt"
if [ "$n_boards" -gt 0 ]; then
  xargs -P "$jobs" -I{} bash -c 'db="$1"; f="$2"; shift 2; run_tidy "$db" m7 "$f" "$@"' _ "$out/m7-units" {} \
    "${board_args[@]}" <"$out/m7-units/boards.txt"
fi
t_tidy=$(( $(date +%s) - start ))

# cppcheck: findings in Eigen or system headers are not ours (-isystem: not even parsed).
cc_opts=(--enable=warning,performance,portability --inline-suppr --error-exitcode=1 -j "$jobs" -q
         --suppress='*:/usr/include/*' --template='{file}:{line}:{column}: warning: {message} [cppcheck-{id}]')
echo "[static] cppcheck ($(cppcheck --version)): host units (unix64)$([ "$boards" = 1 ] && echo ', cortex-m7 units (unix32)')"
cc_rc=0
: >"$out/cppcheck.log"
if [ "$n_host" -gt 0 ]; then
  cppcheck "${cc_opts[@]}" --platform=unix64 --project="$out/host/compile_commands.json" >>"$out/cppcheck.log" 2>&1 ||
    cc_rc=$?
fi
n_m7=0
[ "$boards" = 1 ] && n_m7=$(list_files "$out/m7-units/compile_commands.json" / | grep -c . || true)
if [ "$n_m7" -gt 0 ]; then
  cppcheck "${cc_opts[@]}" --platform=unix32 --project="$out/m7-units/compile_commands.json" >>"$out/cppcheck.log" 2>&1 ||
    cc_rc=$?
fi
t_total=$(( $(date +%s) - start ))

# Summary: unique findings (a header's finding is reported once, not per unit), per check.
python3 - "$out" "$root" "$n_host" "$n_boards" "$n_m7" "$cc_rc" "$t_tidy" "$t_total" "$boards" <<'EOF'
import collections, glob, os, re, sys
out, root, n_host, n_boards, n_m7, cc_rc, t_tidy, t_total, boards = sys.argv[1:]
diag = re.compile(r'^(/[^:]+):(\d+):(\d+): (warning|error): (.*?) \[([^\]]+)\]$')
findings, failed = {}, []
for rc_file in sorted(glob.glob(os.path.join(out, 'tidy', '*.rc'))):
    base = rc_file[:-3]
    unit = open(base + '.file').read().strip()
    text = open(base + '.log', errors='replace').read() + open(base + '.err', errors='replace').read()
    hits = 0
    for line in text.splitlines():
        m = diag.match(line)
        if m:
            hits += 1
            findings.setdefault((m[1], int(m[2]), int(m[3]), m[6].replace(',-warnings-as-errors', '')), m[5])
    rc = int(open(rc_file).read().strip() or 1)
    if rc != 0 and hits == 0:
        failed.append(unit)  # clang-tidy failed without a diagnostic: a tool failure
cc_hits = 0
for line in open(os.path.join(out, 'cppcheck.log'), errors='replace'):
    m = diag.match(line.strip())
    if m:
        cc_hits += 1
        findings.setdefault((m[1], int(m[2]), int(m[3]), m[6]), m[5])
if int(cc_rc) != 0 and cc_hits == 0:
    failed.append('cppcheck (exit %s, see %s)' % (cc_rc, os.path.join(out, 'cppcheck.log')))
per_check = collections.Counter(k[3] for k in findings)
print('[static] checked: clang-tidy %s units (%s host, %s hal/boards cortex-m7), cppcheck %d units (%s host, %s cortex-m7)'
      % (int(n_host) + int(n_boards), n_host, n_boards, int(n_host) + int(n_m7), n_host, n_m7))
if boards != '1':
    print('[static] NOTE: hal/boards skipped (VMNAV_SA_SKIP_BOARDS=1)')
if os.environ.get('VMNAV_SA_ONLY'):
    print('[static] NOTE: only units matching VMNAV_SA_ONLY=%s' % os.environ['VMNAV_SA_ONLY'])
for (f, l, c, check), msg in sorted(findings.items()):
    print('%s:%d:%d: [%s] %s' % (os.path.relpath(f, root), l, c, check, msg))
for u in failed:
    print('[static] tool failure: %s' % u)
print('[static] findings per check:' + ('' if per_check else ' none'))
for check, n in per_check.most_common():
    print('  %4d  %s' % (n, check))
print('[static] %d finding(s), %d tool failure(s); clang-tidy %s s, total %s s'
      % (len(findings), len(failed), t_tidy, t_total))
sys.exit(1 if findings or failed else 0)
EOF
