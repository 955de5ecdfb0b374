#!/usr/bin/env bash
# The written man pages (docs/man/) against the tools' --help: every long option a tool (or one of
# its commands) accepts is documented in its page, and each page renders without a warning.
#   man_pages_test.sh MAN_DIR ROBIAN ROBIAN_BOARD [ROBIAN_WORKBENCH]
set -euo pipefail
man_dir=$1 robian=$2 board=$3 workbench=${4:-}
status=0
fail() { printf 'man_pages_test: %s\n' "$*" >&2; status=1; }

# check PAGE HELP_TEXT: each --option of the help must appear in the page (roff writes \-\-option).
check() {
  local page=$1 help=$2 option
  [ -f "$page" ] || { fail "$page missing"; return; }
  for option in $(grep -oE -- '--[a-z][a-z0-9-]*' <<< "$help" | sort -u); do
    grep -qF -- "${option//-/\\-}" "$page" || fail "$(basename "$page"): $option is not documented"
  done
  local warnings
  warnings=$(LC_ALL=C.UTF-8 MANWIDTH=80 man --warnings -l "$page" 2>&1 > /dev/null || true)
  [ -z "$warnings" ] || fail "$(basename "$page") renders with warnings: $warnings"
}

# help_of TOOL ARGS...: the tool's help text in HELP; a failure or no text fails the test.
help_of() {
  HELP=$(QT_QPA_PLATFORM=offscreen "$@" 2>/dev/null) || { fail "$* failed"; HELP=; }
  [ -n "$HELP" ] || fail "$* printed nothing"
}
help_of "$robian" --help
help=$HELP
for command in init grad run settings sweep "sweep collect" "sweep point"; do
  help_of "$robian" $command --help
  help+=$'\n'$HELP
done
check "$man_dir/robian.1" "$help"
for command in init grad run settings sweep; do
  grep -q "^\.SS robian $command" "$man_dir/robian.1" || fail "robian.1 has no section for $command"
done
help_of "$board" --help
check "$man_dir/robian-board.1" "$HELP"
if [ -n "$workbench" ]; then
  help_of "$workbench" --help
  check "$man_dir/robian-workbench.1" "$HELP"
fi
exit $status
