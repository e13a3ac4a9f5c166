#!/usr/bin/env bash
# Rewrites the parameter table of docs/parameters.md from the code's table
# (fuzzy_slam_offline --list-params); the text around the table is kept.
# OfflineRunner.ParametersDocMatchesTheCode fails until this has been run.
#
#   bash scripts/update_parameters_doc.sh            (after scripts/build.sh)
#   bash scripts/update_parameters_doc.sh --check    exit 1 and show the diff if stale
#
# FUZZY_SLAM_OFFLINE (the binary) and FUZZY_SLAM_PARAMETERS_DOC (the file)
# override the defaults below.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$root/scripts/workspace.sh"
offline="${FUZZY_SLAM_OFFLINE:-$FUZZY_SLAM_WS/devel/lib/fuzzy_slam/fuzzy_slam_offline}"
doc="${FUZZY_SLAM_PARAMETERS_DOC:-$root/docs/parameters.md}"
check=false
case "${1:-}" in
  --check) check=true ;;
  "") ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac
if [[ ! -x "$offline" ]]; then
  echo "update_parameters_doc: $offline not found; build first: JOBS=2 bash scripts/build.sh" >&2
  exit 2
fi
[[ -f "$doc" ]] || { echo "update_parameters_doc: $doc not found" >&2; exit 2; }

table="$(mktemp)" new="$(mktemp)"
trap 'rm -f "$table" "$new"' EXIT
"$offline" --list-params > "$table"
header="$(head -n 1 "$table")"
# The table starts at the header line --list-params prints and ends at the
# first line that is not a table row.
awk -v header="$header" -v table="$table" '
  !done && $0 == header { while ((getline row < table) > 0) print row; skipping = 1; done = 1; next }
  skipping && /^\|/ { next }
  { skipping = 0; print }
  END { if (!done) exit 3 }
' "$doc" > "$new" || {
  echo "update_parameters_doc: no line '$header' in $doc to put the table at" >&2
  exit 2
}
if cmp -s "$doc" "$new"; then
  echo "update_parameters_doc: $doc is up to date"
  exit 0
fi
if $check; then
  echo "update_parameters_doc: $doc differs from --list-params:" >&2
  diff -u "$doc" "$new" >&2 || true
  exit 1
fi
cp "$new" "$doc"
echo "update_parameters_doc: rewrote the table in $doc"
