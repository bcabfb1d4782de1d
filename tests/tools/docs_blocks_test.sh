#!/usr/bin/env bash
# The README's and docs/*.md's runnable blocks run as written.
#
#   docs_blocks_test.sh BUILD_DIR SOURCE_DIR
#
# Every line of every ```sh block (not ```sh template) runs from a scratch
# folder that links to the checkout's folders and to the build as build/,
# so the commands see the paths they name and what they write lands in
# the scratch folder, not the tree. A few commands that take minutes run
# with a limit added (listed below, printed when used); a few are left out,
# each with its reason. Any line that fails fails the test, with its output.
set -uo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/selene-docs.XXXXXX")
trap 'rm -rf "$work"' EXIT
for entry in "$src"/*; do
  name=$(basename "$entry")
  [[ $name == build* ]] && continue
  ln -s "$entry" "$work/$name"
done
ln -s "$build" "$work/build"
# generated terrain goes to the scratch folder's own cache
export SELENE_CACHE_DIR="$work/cache"

# pattern (extended regex on the command) -> what is appended to it, and why
limits=(
  'run tools/scenarios/shackleton_malapert_analog\.yaml|--set traverse.stop_after_m=3000|the 570 km run takes about a minute'
  'run tools/scenarios/field_trial_analog\.yaml|--duration 300|the 56 min drive takes half a minute'
  'run tools/scenarios/default\.yaml --batch --out runs/demo|--duration 60|the whole loop takes a minute'
  'bench render$|--frames 3 --los 20 --pipeline-seconds 1 --warp-samples 1|sixty frames a size and the pipeline take seconds each'
)
# pattern -> the exit status the documentation promises, when not 0
expect=(
  'validate tools/scenarios/field_trial_commands\.csv|3|the shipped plan has acceleration and jerk violations and a stall, which the text says'
)
skips=(
  'sweeps/shackleton_malapert_10km\.yaml|100 runs of 10 km take minutes; SweepFile.EveryShippedSweepIsValid loads every run of it'
)

failed=0 ran=0
declare -A seen  # a command written twice (README and a docs page) runs once
run_line() {  # file, line number, command
  local file=$1 at=$2 cmd=$3 extra="" why=""
  local key=${cmd%%#*}
  key=${key%"${key##*[![:space:]]}"}
  if [[ -n ${seen[$key]:-} ]]; then
    echo "same  $file:$at: as ${seen[$key]}"
    return
  fi
  seen[$key]="$file:$at"
  for s in "${skips[@]}"; do
    if [[ $cmd =~ ${s%%|*} ]]; then
      echo "skip  $file:$at: $cmd  (${s#*|})"
      return
    fi
  done
  for l in "${limits[@]}"; do
    local pat=${l%%|*} rest=${l#*|}
    if [[ $cmd =~ $pat ]]; then
      extra=" ${rest%%|*}"
      why=${rest#*|}
    fi
  done
  local strip=${cmd%%#*}  # the command without its trailing comment
  echo "run   $file:$at: $strip${extra:+ [+$extra${why:+: $why}]}"
  local want=0
  for e in "${expect[@]}"; do
    local pat=${e%%|*} rest=${e#*|}
    [[ $cmd =~ $pat ]] && want=${rest%%|*}
  done
  local out rc t0=$SECONDS
  out=$(cd "$work" && timeout 300 bash -c "$strip$extra" 2>&1 </dev/null)
  rc=$?
  echo "      exit $rc in $((SECONDS - t0)) s"
  if ((rc != want)); then
    echo "FAIL  $file:$at: $strip$extra (exit status $rc, expected $want)"
    echo "$out" | tail -20 | sed 's/^/      /'
    failed=$((failed + 1))
  fi
  ran=$((ran + 1))
}

for doc in "$src/README.md" "$src"/docs/*.md; do
  rel=${doc#"$src/"}
  in_block=0 n=0 pending="" start=0
  while IFS= read -r line || [[ -n $line ]]; do
    n=$((n + 1))
    if ((in_block == 0)); then
      [[ $line == '```sh' ]] && in_block=1
      continue
    fi
    if [[ $line == '```' ]]; then
      in_block=0
      continue
    fi
    [[ -z ${line// /} || $line =~ ^[[:space:]]*# ]] && continue
    if [[ -z $pending ]]; then start=$n; fi
    if [[ $line == *\\ ]]; then
      pending+="${line%\\} "
      continue
    fi
    run_line "$rel" "$start" "$pending$line"
    pending=""
  done <"$doc"
done
echo "$ran commands run, $failed failed"
((ran > 0 && failed == 0))
