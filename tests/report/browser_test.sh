#!/usr/bin/env bash
# The report pages in a real browser. For each page (every method of
# `imucal calibrate --report`, a magnetometer ellipsoid, raw unsigned counts,
# `imucal session --report`, `imucal report` with the Allan deviation),
# headless Chromium renders it to OUTDIR/<name>.png and dumps its DOM; the
# test passes when
#  - Chromium logs no console message for the page (with --enable-logging it
#    writes each one as "CONSOLE"; the page has no script, so any message is an
#    error such as an SVG attribute it could not parse). A control page with
#    NaN coordinates must produce such messages, proving the check sees them;
#  - the DOM holds every figure of the file with the same SVG elements and
#    labels (counted per class: lines, spans, span labels, ticks, legends,
#    bars, directions, markers, table cells), and each kind of plot has the
#    elements it needs (at least 3 lines and their legend, tick labels, 2 axis
#    titles; bars with their pose labels; two hemispheres; Allan curves);
#  - the PNG is a PNG of the window's size.
# Usage: browser_test.sh /path/to/imucal /path/to/chromium OUTDIR
set -u
IMUCAL="$1"
CHROMIUM="$2"
OUT="$3"
WORK="$OUT/work"
. "$(dirname "${BASH_SOURCE[0]}")/../cli/lib.sh"
cli_test_setup "$WORK"
rm -f "$OUT"/*.png

# render NAME PAGE: NAME.png, NAME.dom and NAME.log (Chromium's stderr) in OUT / WORK.
# The networking flags keep Chromium from waiting on a closed network; a fresh
# profile per page.
render() {
  local name="$1" file="$2" profile
  profile="$(mktemp -d "$WORK/profile.XXXXXX")"
  timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --enable-logging=stderr --v=0 --hide-scrollbars \
    --window-size=1000,4200 --screenshot="$OUT/$name.png" --dump-dom "file://$WORK/$file" \
    > "$name.dom" 2> "$name.log"
  local rc=$?
  rm -rf "$profile"
  return $rc
}

# dom_check NAME PAGE KINDS: the DOM against the file, and the plots it must have
# (KINDS: space-separated figure ids that must be present).
dom_check() {
  local name="$1" file="$2" kinds="$3"
  if python3 - "$file" "$name.dom" "$kinds" > py.txt 2>&1 <<'EOF'
import sys, re
from html.parser import HTMLParser
CLASSES = ['line', 'marker', 'span', 'span-label', 'tick-label', 'axis-label', 'legend-label',
           'plot-title', 'bar', 'bar-na', 'category-label', 'direction', 'hemisphere-disc',
           'hemisphere-label', 'coverage', 'table-head', 'table-cell']
class Counter(HTMLParser):
    def __init__(self):
        super().__init__()
        self.fig, self.depth, self.counts, self.texts = None, 0, {}, {}
    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == 'figure' and a.get('id'):
            self.fig = a['id']
            self.counts[self.fig] = {'svg': 0}
            self.texts[self.fig] = []
        if self.fig is None: return
        if tag == 'svg': self.counts[self.fig]['svg'] += 1
        for c in (a.get('class') or '').split():
            if c in CLASSES: self.counts[self.fig][c] = self.counts[self.fig].get(c, 0) + 1
    def handle_endtag(self, tag):
        if tag == 'figure': self.fig = None
    def handle_data(self, d):
        if self.fig is not None and d.strip(): self.texts[self.fig].append(d.strip())
def parse(path):
    p = Counter()
    p.feed(open(path, encoding='utf-8').read())
    return p
src, dom = parse(sys.argv[1]), parse(sys.argv[2])
assert dom.counts, 'the DOM has no figures'
assert list(src.counts) == list(dom.counts), (list(src.counts), list(dom.counts))
for fid in src.counts:
    assert src.counts[fid] == dom.counts[fid], (fid, src.counts[fid], dom.counts[fid])
    assert src.texts[fid] == dom.texts[fid], (fid, 'texts differ')
for fid in sys.argv[3].split():
    assert fid in dom.counts, 'missing figure ' + fid
def n(fid, c): return dom.counts[fid].get(c, 0)
for fid, c in dom.counts.items():
    if re.match(r'fig-(accel|gyro|mag)-(raw|cal)$', fid):
        assert n(fid, 'line') >= 3 and n(fid, 'legend-label') >= 3, (fid, c)
        assert n(fid, 'tick-label') >= 6 and n(fid, 'axis-label') == 2 and n(fid, 'plot-title') == 1, (fid, c)
        assert n(fid, 'span-label') <= n(fid, 'span'), (fid, c)
    elif fid.startswith('fig-bars'):
        assert n(fid, 'bar') + n(fid, 'bar-na') == n(fid, 'category-label') >= 3, (fid, c)
        assert n(fid, 'tick-label') >= 3 and n(fid, 'axis-label') == 1 and n(fid, 'legend-label') == 1, (fid, c)
    elif fid.startswith('fig-sphere'):
        assert n(fid, 'hemisphere-disc') == 2 and n(fid, 'hemisphere-label') == 2, (fid, c)
        assert n(fid, 'direction') >= 6 and n(fid, 'coverage') == 1, (fid, c)
    elif fid.startswith('fig-allan'):
        assert c['svg'] == 2 and n(fid, 'tick-label') >= 4 and n(fid, 'axis-label') == 2, (fid, c)
        assert n(fid, 'table-head') == 4 and n(fid, 'table-cell') >= 4, (fid, c)
    else:
        raise AssertionError('unknown figure ' + fid)
print({fid: sum(v for k, v in c.items()) for fid, c in dom.counts.items()})
EOF
  then ok "$name: the DOM holds every plot's elements and labels ($(tail -1 py.txt | cut -c1-150))"
  else bad "$name: the DOM holds every plot's elements and labels"; sed 's/^/     | /' py.txt | tail -5; fi
}

# page NAME FILE KINDS: render, no console message, a PNG of the window's size, the DOM check.
page() {
  local name="$1" file="$2" kinds="$3"
  if ! render "$name" "$file"; then bad "$name: chromium renders the page"; return; fi
  if grep -q "CONSOLE" "$name.log"; then
    bad "$name: no console message"; grep "CONSOLE" "$name.log" | head -5 | sed 's/^/     | /'
  else
    ok "$name: no console message"
  fi
  if python3 -c "
import struct, sys
b = open('$OUT/$name.png', 'rb').read()
assert b[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
w, h = struct.unpack('>II', b[16:24])
assert (w, h) == (1000, 4200), (w, h)
assert len(b) > 20000, len(b)" 2> py.txt; then ok "$name: $OUT/$name.png"; else bad "$name: the PNG"; cat py.txt; fi
  dom_check "$name" "$file" "$kinds"
}

TIME="fig-accel-raw fig-accel-cal"
BARS="fig-bars-before fig-bars-after"

# --- the control: a page Chromium must complain about (NaN coordinates)
printf '<!DOCTYPE html><html><body><svg width="10" height="10"><polyline points="0,0 NaN,1"/><rect x="nan" width="3" height="3"/></svg></body></html>' > control.html
render control control.html
[ "$(grep -c 'CONSOLE.*Error' control.log)" -ge 2 ] \
  && ok "control: NaN coordinates give console errors that the check sees" \
  || { bad "control: NaN coordinates give console errors that the check sees"; tail -5 control.log; }
rm -f "$OUT/control.png"

# --- the pages: simulated sessions of known sensors
"$IMUCAL" simulate --procedure sequence --pose +x:6 --pose +y:6 --pose +z:6 --seed 3 -o gs.csv > /dev/null
"$IMUCAL" simulate --procedure six-position --seed 2 -o six.csv > /dev/null
"$IMUCAL" simulate --procedure multi-position --seed 5 -o mp.csv > /dev/null
"$IMUCAL" simulate --procedure ferraris --seed 3 -o f.csv > /dev/null
"$IMUCAL" simulate --procedure ferraris --counts unsigned --seed 4 -o u.csv > /dev/null
"$IMUCAL" simulate --procedure still --duration-s 1200 --seed 8 -o still.csv > /dev/null
awk -F, -v OFS=, 'NR == 1 || NR % 10 == 2 { print $1, $2, $3, $4 }' mp.csv > tumble.csv
"$IMUCAL" simulate --procedure multi-position --sensor ideal --poses 41 -o mp_ideal.csv > /dev/null
awk -F, -v OFS=, 'NR == 1 { print "t,mx,my,mz"; next } NR % 20 == 0 {
  printf "%s,%.4f,%.4f,%.4f\n", $1, 40 * 1.1 * $2 + 12, 40 * 0.9 * $3 - 7, 40 * $4 + 3 }' mp_ideal.csv > mag.csv

run() { "$@" > run.txt 2>&1 || { bad "run: $*"; tail -3 run.txt; }; }
run "$IMUCAL" calibrate --method gram-schmidt --input gs.csv --input-gravity 16384 -o gs.json --report gram-schmidt.html
run "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 -o six.json --report six-position.html
run "$IMUCAL" calibrate --method multi-position --input mp.csv --input-gravity 16384 -o mp.json --report multi-position.html
run "$IMUCAL" calibrate --method ferraris --input f.csv --gyro-sensitivity 131 -o f.json --report ferraris.html
run "$IMUCAL" calibrate --method ferraris --input u.csv --gyro-sensitivity 83.25 -o u.json --report ferraris-unsigned.html
run "$IMUCAL" calibrate --method ellipsoid --input tumble.csv -o ell.json --report ellipsoid.html
run "$IMUCAL" calibrate --method ellipsoid --channel mag --input mag.csv -o mag.json --report ellipsoid-mag.html
run "$IMUCAL" session --method multi-position --input mp.csv --input-gravity 16384 --gyro-units-per-dps 131 \
  --still-s 3 --no-progress -o ses.json --report session-multi-position.html
run "$IMUCAL" report --input six.csv --calibration six.json --noise-input still.csv -o report-noise.html

page gram-schmidt gram-schmidt.html "$TIME fig-gyro-raw $BARS"
page six-position six-position.html "$TIME fig-gyro-raw $BARS"
page multi-position multi-position.html "$TIME fig-gyro-raw fig-gyro-cal $BARS fig-sphere-0"
page ferraris ferraris.html "$TIME fig-gyro-raw fig-gyro-cal $BARS"
page ferraris-unsigned ferraris-unsigned.html "$TIME fig-gyro-raw fig-gyro-cal $BARS"
page ellipsoid ellipsoid.html "$TIME fig-sphere-0"
page ellipsoid-mag ellipsoid-mag.html "fig-mag-raw fig-mag-cal fig-sphere-0"
page session-multi-position session-multi-position.html "$TIME $BARS fig-sphere-0"
page report-noise report-noise.html "$TIME $BARS fig-sphere-0 fig-allan-0 fig-allan-1"

cli_test_finish
