#!/usr/bin/env bash
# Checks that the API reference renders its formulas offline with the local MathJax
# (cmake/ImucalDocs.cmake links html/mathjax to Debian's libjs-mathjax): headless Chromium,
# with every network feature off, loads each page that has formulas from file:// and dumps
# the DOM once MathJax ran; every formula must have been typeset (one MathJax element per
# formula script) and none may carry "Math Processing Error".
# Usage: check_mathjax.sh DOCS_HTML_DIR WORK_DIR [CHROMIUM]
set -euo pipefail
html="$(cd "$1" && pwd)"
work="$2"
chromium="${3:-chromium}"
rm -rf "$work" && mkdir -p "$work"
if [ ! -e "$html/mathjax/MathJax.js" ]; then
  echo "FAILED: $html/mathjax/MathJax.js is missing (no local MathJax: install libjs-mathjax)" >&2
  exit 1
fi
# the pages with formulas: Doxygen writes \( .. \) inline and \[ .. \] displayed
pages=$(grep -l -e '\\(' -e '\\\[' "$html"/*.html || true)
if [ -z "$pages" ]; then
  echo "FAILED: no page of $html has a formula (\\( or \\[)" >&2
  exit 1
fi
# occurrences of a pattern in a file (0 when none)
count() { { grep -o -e "$1" "$2" || true; } | wc -l; }
checked=0
for page in $pages; do
  name="$(basename "$page" .html)"
  want=$(($(count '\\(' "$page") + $(count '\\\[' "$page")))
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$work/profile" --virtual-time-budget=15000 \
    --dump-dom "file://$page" > "$work/$name.dom" 2> "$work/$name.log" || {
    echo "FAILED: chromium could not load $page" >&2
    tail -20 "$work/$name.log" >&2
    exit 1
  }
  if grep -q 'Math Processing Error' "$work/$name.dom"; then
    echo "FAILED: $name.html: MathJax reports a Math Processing Error" >&2
    exit 1
  fi
  # every typeset formula (inline or displayed) is one MathJax span
  spans=$(count 'class="MathJax"' "$work/$name.dom")
  echo "$name.html: $want formulas, $spans typeset by MathJax"
  if [ "$spans" -lt "$want" ]; then
    echo "FAILED: $name.html: $spans of $want formulas typeset (MathJax did not run offline?)" >&2
    exit 1
  fi
  checked=$((checked + 1))
done
echo "mathjax offline: $checked pages, all formulas typeset"
