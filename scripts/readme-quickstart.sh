#!/usr/bin/env bash
# Runs the README's quickstart verbatim: every ```sh block that follows a line
# `<!-- quickstart -->`, in order, in one fresh temporary directory, with the release binaries
# of this checkout first on PATH (as `cargo install --path …` would put them). Prints each
# command (`$ …`) and what it printed (standard output and error), so that scripts/results.sh
# can show the transcript as the expected output. Fails on the first failing command.
#
#   scripts/readme-quickstart.sh [README]      (default: README.md; a few seconds)
set -euo pipefail
cd "$(dirname "$0")/.."
readme=$(realpath "${1:-README.md}")
cargo build --release -q -p firmware-sim -p host-trainer
export PATH="$PWD/target/release:$PATH"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# The commands of the marked blocks, one per line (a line ending in `\` continues).
awk '/^<!-- quickstart -->$/ { armed = 1; next }
     armed && /^```sh$/ { inside = 1; armed = 0; next }
     inside && /^```$/ { inside = 0; next }
     inside { print }' "$readme" >"$dir/.commands"
[ -s "$dir/.commands" ] || { echo "readme-quickstart.sh: no quickstart block in $readme" >&2; exit 1; }
cd "$dir"
cmd=
while IFS= read -r line; do
  cmd+="$line"
  case "$line" in *\\) cmd="${cmd%\\} "; continue ;; esac
  [ -z "${cmd// }" ] && { cmd=; continue; }
  case "$cmd" in \#*) cmd=; continue ;; esac
  printf '$ %s\n' "$cmd"
  if ! bash -euo pipefail -c "$cmd" 2>&1; then
    echo "readme-quickstart.sh: failed: $cmd" >&2
    exit 1
  fi
  cmd=
done <"$dir/.commands"
