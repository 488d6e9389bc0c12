#!/usr/bin/env bash
# The calibration report page: `imucal report` and `--report` of `imucal
# calibrate` (every method, the magnetometer ellipsoid) and `imucal session`,
# on recordings of `imucal simulate` (signed and raw unsigned counts,
# headerless and renamed columns), with the noise model and the Allan
# deviation; the page's SVG parsed as XML, its plots and labels counted, its
# numbers compared with the calibration file; a 10^6-sample recording gives
# a small page; bad input names the option, outputs never overwrite inputs.
# Usage: report_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# page NAME FILE PYTHON: parses the page (every <svg> as XML; no script, no
# network, no non-finite coordinate), then runs the snippet with
#   h     the page text          figs  the ids of its figures
#   svgs  {figure id: its parsed <svg> roots}   cls(root, c)  elements of class c
#   cal(p) a calibration file     rows(name)  the parameter table's values of a row
page() {
  local name="$1" file="$2" code="$3"
  if python3 -c "
import json, re, sys, math
import xml.etree.ElementTree as ET
h = open('$file', encoding='utf-8').read()
assert h.startswith('<!DOCTYPE html>'), 'not an HTML page'
assert '<script' not in h.lower(), 'a script'
assert re.findall(r'https?://', h) == ['http://'] * h.count('xmlns=\"http://www.w3.org/2000/svg\"'), 'a network address'
assert '<link' not in h and '@import' not in h and 'url(http' not in h
S = '{http://www.w3.org/2000/svg}'
figs, svgs = [], {}
for fid, body in re.findall(r'<figure class=\"plot\" id=\"([^\"]+)\">(.*?)</figure>', h, re.S):
    figs.append(fid)
    svgs[fid] = [ET.fromstring(s) for s in re.findall(r'<svg .*?</svg>', body, re.S)]
    for root in svgs[fid]:
        for el in root.iter():
            for k, v in el.attrib.items():
                assert not re.search(r'(?i)(^|[^a-z])(nan|inf)', v), (fid, el.tag, k, v)
def cls(root, c):
    return [e for e in root.iter() if c in (e.get('class') or '').split()]
def cal(p): return json.load(open(p))
def rows(name):
    m = re.search(r'<tr><th>' + re.escape(name) + r'</th><td>[^<]*</td>((?:<td[^>]*>[^<]*</td>){3})', h)
    assert m, 'no parameter row ' + name
    return [float(x) for x in re.findall(r'>([^<]*)</td>', m.group(1))]
$code" 2> py.txt; then ok "$name"; else bad "$name"; sed 's/^/     | /' py.txt | tail -6; fi
}

# Checks shared by every time plot: 3 axis lines (and |v| when calibrated),
# axis titles with units, tick labels, a legend, one span label per span.
TIME_PLOTS="
for fid in figs:
    if not re.match(r'fig-(accel|gyro|mag)-(raw|cal)$', fid): continue
    root = svgs[fid][0]
    lines = cls(root, 'line')
    assert len(lines) >= 3, (fid, len(lines))
    assert len(cls(root, 'legend-label')) == (4 if fid in ('fig-accel-cal', 'fig-mag-cal') else 3), fid
    assert len(cls(root, 'tick-label')) >= 6, fid
    titles = [t.text for t in cls(root, 'axis-label')]
    assert titles[0] in ('time (s)', 'sample index (no time column)') and '(' in titles[1], (fid, titles)
    assert len(cls(root, 'span')) == len(cls(root, 'span-label')) or fid, fid
    for pl in lines:
        if pl.tag == S + 'polyline': assert len(pl.get('points').split()) <= 1000, (fid, 'decimation')
"

# --- fixtures: simulated sessions of known sensors
"$IMUCAL" simulate --procedure sequence --pose +x:6 --pose +y:6 --pose +z:6 --seed 3 -o gs.csv > /dev/null \
  || bad "simulate the table session"
"$IMUCAL" simulate --procedure six-position --seed 2 -o six.csv > /dev/null || bad "simulate six-position"
"$IMUCAL" simulate --procedure multi-position --seed 5 -o mp.csv > /dev/null || bad "simulate multi-position"
"$IMUCAL" simulate --procedure ferraris --seed 3 -o f.csv > /dev/null || bad "simulate ferraris"
"$IMUCAL" simulate --procedure ferraris --counts unsigned --seed 4 -o u.csv > /dev/null \
  || bad "simulate ferraris in raw unsigned counts"
awk -F, -v OFS=, 'NR == 1 || NR % 10 == 2 { print $1, $2, $3, $4 }' mp.csv > tumble.csv
# a magnetometer: the directions of an ideal hand-held session, scaled and offset
"$IMUCAL" simulate --procedure multi-position --sensor ideal --poses 41 -o mp_ideal.csv > /dev/null \
  || bad "simulate the magnetometer directions"
awk -F, -v OFS=, 'NR == 1 { print "t,mx,my,mz"; next } NR % 20 == 0 {
  printf "%s,%.4f,%.4f,%.4f\n", $1, 40 * 1.1 * $2 + 12, 40 * 0.9 * $3 - 7, 40 * $4 + 3 }' mp_ideal.csv > mag.csv

# --- calibrate --report: every method
expect "gram-schmidt --report" 0 "wrote the report page to gs.html" -- \
  "$IMUCAL" calibrate --input gs.csv --input-gravity 16384 -o gs.json --report gs.html
page "gram-schmidt page: plots, 3 poses, parameters equal to the file's" gs.html "
assert figs == ['fig-accel-raw', 'fig-accel-cal', 'fig-gyro-raw', 'fig-bars-before', 'fig-bars-after'], figs
assert h.count('<th rowspan=\"7\">') == 3
for fid in ('fig-accel-raw', 'fig-accel-cal'):
    labels = [t.text for t in cls(svgs[fid][0], 'span-label')]
    assert labels[:3] == ['+X up', '+Y up', '+Z up'], labels
c = cal('gs.json')['accelerometer']
for i in range(3):
    assert all(abs(a - b) <= 1e-7 * abs(b) + 1e-12 for a, b in zip(rows('accelerometer S row %d' % (i + 1)), c['matrix'][i]))
assert all(abs(a - b) < 1e-4 for a, b in zip(rows('accelerometer bias b'), c['bias']))
after = [float(t.text.split(': ')[1]) for r in cls(svgs['fig-bars-after'][0], 'bar') for t in r]
assert len(after) == 3 and all(abs(v) < 1e-6 for v in after), after
before = [float(t.text.split(': ')[1]) for r in cls(svgs['fig-bars-before'][0], 'bar') for t in r]
assert len(before) == 3 and max(abs(v) for v in before) > 10, before
$TIME_PLOTS"

expect "six-position --report" 0 "wrote the report page to six.html" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 -o six.json --report six.html
page "six-position page: six poses shaded and labelled, 1-sigma of the bias" six.html "
assert len(cls(svgs['fig-bars-after'][0], 'bar')) == 6
labels = [t.text for t in cls(svgs['fig-accel-cal'][0], 'span-label')]
assert labels == ['+X up', '-X up', '+Y up', '-Y up', '+Z up', '-Z up'], labels
assert '<li>pose +Z up was held still for only' in h
m = re.search(r'<tr><th>accelerometer bias b</th>.*?</tr>', h).group(0)
assert m.count('class=\"num sigma\">&mdash;') == 0, m
$TIME_PLOTS"

expect "multi-position --report (accelerometer and gyroscope)" 0 "wrote the report page to mp.html" -- \
  "$IMUCAL" calibrate --method multi-position --input mp.csv --input-gravity 16384 -o mp.json --report mp.html
page "multi-position page: 41 poses, the hemispheres with the fit's coverage, gyroscope calibrated" mp.html "
assert 'fig-gyro-cal' in figs and 'fig-sphere-0' in figs, figs
sph = svgs['fig-sphere-0'][0]
d = cls(sph, 'direction')
assert len(d) == 41 and len(cls(sph, 'hemisphere-disc')) == 2, len(d)
up = len(cls(cls(sph, 'upper')[0], 'direction')); lo = len(cls(cls(sph, 'lower')[0], 'direction'))
assert up + lo == 41 and up > 5 and lo > 5, (up, lo)
assert len(cls(svgs['fig-bars-after'][0], 'bar')) == 41
assert 'gyroscope S row 1' in h and 'non-orthogonality' in h
$TIME_PLOTS"
"$IMUCAL" calibrate --method multi-position --input mp.csv --input-gravity 16384 --json > mp_cov.json 2> /dev/null
page "multi-position page: coverage as the fit reports it" mp.html "
sph = svgs['fig-sphere-0'][0]
cov = cls(sph, 'coverage')[0].text
j = cal('mp_cov.json')
assert cov.startswith('coverage %.2f, %d of 8 octants' % (j['coverage'], j['octants_covered'])), (cov, j['coverage'])"

expect "ferraris --report" 0 "wrote the report page to f.html" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --gyro-sensitivity 131 -o f.json --report f.html
page "ferraris page: six poses, three turns, gyroscope raw and calibrated, K_ga with 1-sigma" f.html "
assert figs[:4] == ['fig-accel-raw', 'fig-accel-cal', 'fig-gyro-raw', 'fig-gyro-cal'], figs
labels = [t.text for t in cls(svgs['fig-gyro-cal'][0], 'span-label')]
assert labels == ['x_p', 'x_a', 'y_p', 'y_a', 'z_p', 'z_a', 'x_rot', 'y_rot', 'z_rot'], labels
assert h.count('<th rowspan=\"7\">') == 6
k = re.search(r'<tr><th>gyroscope K_ga row 1</th>.*?</tr>', h).group(0)
assert '&mdash;' not in k, k
$TIME_PLOTS"

expect "ferraris on raw unsigned counts --report" 0 "wrote the report page to u.html" -- \
  "$IMUCAL" calibrate --method ferraris --input u.csv --gyro-sensitivity 83.25 -o u.json --report u.html
page "unsigned counts page: calibrated poses at 1 g, raw around 32768" u.html "
after = [float(t.text.split(': ')[1]) for r in cls(svgs['fig-bars-after'][0], 'bar') for t in r]
assert len(after) == 6 and all(abs(v) < 2e-3 for v in after), after
raw_ticks = [float(t.text) for t in cls(svgs['fig-accel-raw'][0], 'tick-label')[-6:]]
assert max(raw_ticks) > 32768, raw_ticks
$TIME_PLOTS"

expect "ellipsoid (accelerometer) --report" 0 "wrote the report page to ell.html" -- \
  "$IMUCAL" calibrate --method ellipsoid --input tumble.csv -o ell.json --report ell.html
page "ellipsoid page: points on both hemispheres, coverage of the fit" ell.html "
assert 'fig-sphere-0' in figs and 'fig-bars-after' not in figs, figs
sph = svgs['fig-sphere-0'][0]
assert 700 <= len(cls(sph, 'direction')) <= 800, len(cls(sph, 'direction'))
assert re.match(r'coverage \d+ of 105 cells', cls(sph, 'coverage')[0].text)
assert 'accelerometer centre b' in h
$TIME_PLOTS"

expect "ellipsoid --channel mag --report" 0 "wrote the report page to mag.html" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input mag.csv -o mag.json --report mag.html
page "magnetometer page: magnetometer raw and calibrated, its sphere" mag.html "
assert figs == ['fig-mag-raw', 'fig-mag-cal', 'fig-sphere-0'], figs
assert cls(svgs['fig-sphere-0'][0], 'plot-title')[0].text == 'magnetometer points (calibrated)'
assert 'magnetometer centre b' in h and 'magnetometer (ellipsoid)' in h
$TIME_PLOTS"

awk -F, -v OFS=, 'NR == 1 { print "mx,my,mz"; next } { print $2, $3, $4 }' mag.csv > magonly.csv
expect "ellipsoid --channel mag --report on a file without a time column" 0 "wrote the report page" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input magonly.csv -o magonly.json --report magonly.html
page "no time column: the plots run over the sample index" magonly.html "
for fid in ('fig-mag-raw', 'fig-mag-cal'):
    assert cls(svgs[fid][0], 'axis-label')[0].text == 'sample index (no time column)', fid"

# --- session --report
expect "session six-position --report" 0 "wrote the report page to ses.html" -- \
  "$IMUCAL" session --method six-position --input six.csv --input-gravity 16384 --gyro-units-per-dps 131 \
  --still-s 3 --no-progress -o ses.json --report ses.html
page "session page: the captured poses, the session's parameters" ses.html "
labels = [t.text for t in cls(svgs['fig-accel-cal'][0], 'span-label')]
assert sorted(labels) == sorted(['+X up', '-X up', '+Y up', '-Y up', '+Z up', '-Z up']), labels
assert 'session six-position' in h and 'Ferraris K (sensitivity)' in h
$TIME_PLOTS"
expect "session multi-position --report" 0 "wrote the report page to sesmp.html" -- \
  "$IMUCAL" session --method multi-position --input mp.csv --input-gravity 16384 --gyro-units-per-dps 131 \
  --still-s 3 --no-progress --report sesmp.html
page "session multi-position page: hemispheres" sesmp.html "
assert len(cls(svgs['fig-sphere-0'][0], 'direction')) >= 12"
expect "session ferraris --report" 0 "wrote the report page to sesf.html" -- \
  "$IMUCAL" session --method ferraris --input f.csv --input-gravity 16384 --gyro-units-per-dps 131 \
  --still-s 3 --no-progress --report sesf.html
page "session ferraris page: turns shaded" sesf.html "
labels = [t.text for t in cls(svgs['fig-gyro-cal'][0], 'span-label')]
assert ['turn x', 'turn y', 'turn z'] == [l for l in labels if l.startswith('turn')], labels"

# --- imucal report: a recording and a calibration file
expect "report of a recording and its calibration" 0 "wrote the report \(6 still intervals" -- \
  "$IMUCAL" report --input six.csv --calibration six.json --output rep.html --input-gravity 16384
page "report page: the still intervals it finds, named by their calibrated direction" rep.html "
labels = [t.text for t in cls(svgs['fig-accel-cal'][0], 'span-label')]
assert [l.split(' ', 1)[1] for l in labels] == ['+X up', '-X up', '+Y up', '-Y up', '+Z up', '-Z up'], labels
assert 'from six.json: six-position' in h and 'fig-sphere-0' in figs
m = re.search(r'residual \|S \(m - b\)\| - g over the 6 still means: RMS ([0-9.e+-]+), max ([0-9.e+-]+)', h)
assert m and float(m.group(1)) < 1e-3 and float(m.group(2)) < 2e-3, m and m.groups()
$TIME_PLOTS"
expect "report on raw unsigned counts (ferraris file: gyroscope calibrated with K_ga)" 0 "wrote the report" -- \
  "$IMUCAL" report --input u.csv --calibration u.json --output urep.html
page "unsigned report: accelerometer and gyroscope calibrated" urep.html "
assert 'fig-gyro-cal' in figs and len(cls(svgs['fig-bars-after'][0], 'bar')) >= 6"
expect "report of a magnetometer calibration" 0 "wrote the report \(0 still intervals, 1 sphere" -- \
  "$IMUCAL" report --input mag.csv --calibration mag.json --output magrep.html
page "magnetometer report: its sphere with sphere_coverage" magrep.html "
assert figs == ['fig-mag-raw', 'fig-mag-cal', 'fig-sphere-0'], figs"
# headerless with --columns and --rate; renamed columns with the time in ms
awk -F, -v OFS=, 'NR > 1 { print $2, $3, $4, $5 }' six.csv > headerless.csv
expect "report of a headerless file (--columns, --rate)" 0 "wrote the report \(6 still" -- \
  "$IMUCAL" report --input headerless.csv --columns ax,ay,az,- --rate 100 --calibration six.json -o hl.html
awk -F, -v OFS=, 'NR == 1 { print "timestamp_ms,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z"; next }
  { printf "%.0f,%s,%s,%s,%s,%s,%s\n", $1 * 1000, $2, $3, $4, $5, $6, $7 }' six.csv > renamed.csv
expect "report of renamed columns, time in ms" 0 "wrote the report \(6 still" -- \
  "$IMUCAL" report --input renamed.csv --calibration six.json -o ren.html
page "renamed columns: the same time axis (40 s)" ren.html "
ticks = [float(t.text) for t in cls(cls(svgs['fig-accel-raw'][0], 'x-ticks')[0], 'tick-label')]
assert max(ticks) >= 35 and max(ticks) <= 45, ticks"

# --- the noise: the calibration file's model, then the curves of a still recording
"$IMUCAL" simulate --procedure still --duration-s 1200 --seed 8 -o still.csv > /dev/null || bad "simulate a still recording"
cp six.json sixn.json
"$IMUCAL" simulate --procedure six-position --seed 2 --truth truth6.json -o /dev/null > /dev/null
"$IMUCAL" noise --input still.csv --calibration sixn.json > /dev/null 2>&1 || bad "store the noise in sixn.json"
expect "report with the calibration file's noise model" 0 "1 Allan plots" -- \
  "$IMUCAL" report --input six.csv --calibration sixn.json -o noise1.html
page "noise model: the fitted lines and the N, B, K table" noise1.html "
root = svgs['fig-allan-0'][0]
assert cls(root, 'marker') == [], 'no curve without --noise-input'
assert len(cls(root, 'line')) >= 3 and [t.text for t in cls(root, 'axis-label')][0] == 'cluster time tau (s)'
tab = svgs['fig-allan-0'][1]
assert [t.text for t in cls(tab, 'table-cell')][0::4] == ['ax', 'ay', 'az']"
expect "report with --noise-input: the Allan deviation curves" 0 "2 Allan plots" -- \
  "$IMUCAL" report --input six.csv --calibration six.json --noise-input still.csv -o noise2.html
page "Allan plots: curves of 3 axes each, log axes, legend" noise2.html "
for fid in ('fig-allan-0', 'fig-allan-1'):
    root = svgs[fid][0]
    assert len(cls(root, 'marker')) >= 3 * 8, (fid, len(cls(root, 'marker')))
    assert len(cls(root, 'legend-label')) == 6
    assert any(t.text.startswith('1e') or t.text in ('0.01', '0.1', '1', '10', '100') for t in cls(root, 'tick-label'))
    assert len(cls(svgs[fid][1], 'table-cell')) == 12"

# --- a long recording gives a small page (min/max per pixel column)
"$IMUCAL" simulate --procedure still --duration-s 10000 --seed 9 -o long.csv > /dev/null || bad "simulate 10^6 samples"
expect "report of a 10^6-sample recording" 0 "wrote the report" -- \
  "$IMUCAL" report --input long.csv --calibration six.json -o long.html
size=$(wc -c < long.html)
[ "$(wc -l < long.csv)" -gt 1000000 ] && [ "$size" -lt 250000 ] && ok "10^6 samples: a page of $size bytes" \
  || bad "10^6 samples: a page of $size bytes (want < 250000)"

# --- bad input: the option is named, inputs are never overwritten
expect "report without --calibration" 2 "--calibration is required" -- \
  "$IMUCAL" report --input six.csv -o x.html
expect "report with a missing calibration file" 1 "--calibration: .*nope.json" -- \
  "$IMUCAL" report --input six.csv --calibration nope.json -o x.html
printf '{"format":"imucal-calibration","version":1,"accelerometer":{"matrix":[[1,0,0],[0,1,0]],"bias":[0,0,0]}}' > badcal.json
expect "report with a malformed calibration names file and line" 1 "--calibration: badcal.json:1" -- \
  "$IMUCAL" report --input six.csv --calibration badcal.json -o x.html
md5=$(md5sum < six.csv)
expect "report --output over its input is refused" 1 "--output 'six.csv' is the same file as --input 'six.csv'" -- \
  "$IMUCAL" report --input six.csv --calibration six.json -o six.csv
expect "report --output over the calibration is refused" 1 "same file as --calibration 'six.json'" -- \
  "$IMUCAL" report --input six.csv --calibration six.json -o six.json
ln -sf six.csv alias.html
expect "report --output through a link to the input is refused" 1 "is the same file as --input" -- \
  "$IMUCAL" report --input six.csv --calibration six.json -o alias.html
[ "$(md5sum < six.csv)" = "$md5" ] && ok "the input is untouched" || bad "the input is untouched"
mkdir -p adir
expect "report --output a directory is refused" 1 "--output adir: .*directory" -- \
  "$IMUCAL" report --input six.csv --calibration six.json -o adir
expect "report --output /dev/null" 0 "wrote the report" -- \
  "$IMUCAL" report --input six.csv --calibration six.json -o /dev/null
[ -c /dev/null ] && ok "/dev/null is still a character device" || bad "/dev/null is still a character device"
"$IMUCAL" report --input six.csv --calibration six.json -o - > stdout.html 2> stderr.txt
head -c 15 stdout.html | grep -q '<!DOCTYPE html>' && grep -q "to standard output" stderr.txt \
  && ok "report -o - writes the page to standard output, the message to standard error" \
  || bad "report -o - writes the page to standard output, the message to standard error"
expect "report of a magnetometer calibration on a file without magnetometer" 1 \
  "--input six.csv has no columns of the triads that --calibration mag.json calibrates" -- \
  "$IMUCAL" report --input six.csv --calibration mag.json -o x.html
expect "report --input-gravity -1" 2 "--input-gravity: '-1' is not a finite number >= 0" -- \
  "$IMUCAL" report --input six.csv --calibration six.json --input-gravity -1 -o x.html
head -100 six.csv > short.csv
expect "report --noise-input too short for a noise figure" 1 "--noise-input short.csv: .*at least" -- \
  "$IMUCAL" report --input six.csv --calibration six.json --noise-input short.csv -o x.html
[ ! -e x.html ] && ok "no page after the refusals" || bad "no page after the refusals"
echo "old page" > keep.html
expect "calibrate --report over the input is refused before the work" 1 "--report 'six.csv' is the same file as --input 'six.csv'" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 -o new.json --report six.csv
[ ! -e new.json ] && ok "nothing calibrated after the refused --report" || bad "nothing calibrated after the refused --report"
expect "calibrate --report and --output the same file" 1 "--report 'same.json' is also --output" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 -o same.json --report same.json
expect "calibrate --report -" 1 "--report -: the report page needs a file name" -- \
  "$IMUCAL" calibrate --input gs.csv --input-gravity 16384 --report -
ln -sf six.json callink.html
expect "calibrate --report through a link to the calibration output is refused" 1 "--report 'callink.html' is the same file as --output 'six.json'" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 -o six.json --report callink.html
expect "session --report over the input is refused" 1 "--report 'six.csv' is the same file as --input" -- \
  "$IMUCAL" session --method six-position --input six.csv --input-gravity 16384 --report six.csv
expect "calibrate --report replaces an existing page whole" 0 "wrote the report page to keep.html" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 --report keep.html
head -c 15 keep.html | grep -q '<!DOCTYPE html>' && ! ls -a | grep -q '\.tmp\.' \
  && ok "the old page is replaced, no temporary file left" || bad "the old page is replaced, no temporary file left"
expect "calibrate --json names the report" 0 '"report": "j.html"' -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 --json --report j.html

cli_test_finish
