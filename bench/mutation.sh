#!/usr/bin/env bash
# Mutation testing with mutmut 3 (docs/mutation.md). Not part of ./dp test or CI.
#
#   bench/mutation.sh TARGET [--max-children N]   a fresh full run; TARGET: core | static_tool | sim_plant
#   bench/mutation.sh TARGET run NAME ...          re-run some mutants (globs allowed), results kept
#   bench/mutation.sh TARGET results|show NAME|browse|export-cicd-stats   mutmut's other commands
#   bench/mutation.sh TARGET report                counts per module, survivors by kind (bench/mutation_report.py)
#   bench/mutation.sh TARGET sample N [SEED]       N mutants drawn at random (seeded) instead of all: an estimate
#                                                 when a full run does not fit (bench/mutation_sample.py)
#
# mutmut 3 reads [tool.mutmut] from the pyproject.toml of the directory it runs in, copies the
# source into ./mutants, prepends ./mutants to sys.path and names each mutant by its path below
# that directory. Each target therefore gets its own directory out/mutation/TARGET holding:
#   pyproject.toml = the repository's (pytest markers and options) + bench/mutation/TARGET.toml
#   links to the package folder (core: dp_nodes -> dp_nodes/dp_nodes, so that dp_nodes/core/pid.py
#   is the module dp_nodes.core.pid), to tests/ and to the data the tests read by path from the
#   repository root (core: bags/; sim_plant: static_tool/, for its vessel files) and the other pure
#   packages as plain copies (see bench/mutation/core.toml why): mutmut copies them.
# The mutated copy shadows the editable installs (their finders come after sys.path) and the
# workspace's dp_nodes on PYTHONPATH (mutants/ goes first). Runs at the lowest CPU priority.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target="${1:-}"
case "$target" in
  core) package_link="dp_nodes"; package_dir="$ROOT/dp_nodes/dp_nodes"; extra=(bags static_tool sim_plant) ;;
  static_tool) package_link="$target"; package_dir="$ROOT/$target"; extra=() ;;
  sim_plant) package_link="$target"; package_dir="$ROOT/$target"; extra=(static_tool) ;;
  *) echo "usage: bench/mutation.sh core|static_tool|sim_plant [run args | results | show NAME | browse]" >&2; exit 2 ;;
esac
shift
work="$ROOT/out/mutation/$target"
mkdir -p "$work"
ln -sfn "$package_dir" "$work/$package_link"
ln -sfn "$ROOT/tests" "$work/tests"
ln -sfn "$ROOT/bench/mutation/fast_first.py" "$work/fast_first.py"
for d in "${extra[@]}"; do ln -sfn "$ROOT/$d" "$work/$d"; done
# MUTMUT_ONLY="glob ..." replaces the target's only_mutate (its default subset; see its .toml)
config="$(cat "$ROOT/bench/mutation/$target.toml")"
if [[ -n "${MUTMUT_ONLY:-}" ]]; then
  config="$(python3 -c 'import re, sys
text, globs = sys.argv[1], sys.argv[2].split()
text = re.sub(r"(?ms)^only_mutate = \[.*?\]\n", "", text + "\n")
print(text.replace("[tool.mutmut]\n", "[tool.mutmut]\nonly_mutate = [" + ", ".join(repr(g) for g in globs) + "]\n", 1))' \
    "$config" "$MUTMUT_ONLY")"
fi
{ cat "$ROOT/pyproject.toml"; echo; echo "$config"; } > "$work/pyproject.toml"
# a full run starts from a fresh copy: mutmut copies a file only when it has none yet
if [[ $# -eq 0 || "$1" == -* ]]; then
  rm -rf "$work/mutants"
  set -- run "$@"
fi
cd "$work"
if [[ "${1:-}" == report ]]; then
  exec "$ROOT/dp" python "$ROOT/bench/mutation_report.py"
fi
if [[ "${1:-}" == sample ]]; then
  # from a fresh copy: mutmut makes every mutant (and its test map) on a run whose names match none,
  # then runs the sample
  rm -rf "$work/mutants"
  nice -n 19 "$ROOT/dp" python -m mutmut run 'no_such_mutant*' > /dev/null 2>&1 || true  # it ends saying nothing matched
  mapfile -t names < <("$ROOT/dp" python "$ROOT/bench/mutation_sample.py" "${2:?sample N [SEED]}" "${3:-0}")
  # no names would make `mutmut run` run every mutant
  [[ ${#names[@]} -gt 0 ]] || { echo "bench/mutation.sh: no mutants were made (see mutmut run in $work)" >&2; exit 1; }
  exec nice -n 19 "$ROOT/dp" python -m mutmut run "${names[@]}"
fi
# ./dp python sets the ROS environment and one BLAS thread, as the tests expect
exec nice -n 19 "$ROOT/dp" python -m mutmut "$@"
