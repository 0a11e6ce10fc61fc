#!/usr/bin/env python3
"""Undo the run-file format change (seed string, goal-start fields) on result trees written by
the current code and compare each file with the hashes of tests/data/golden.txt at an earlier
commit. Edit the commit and the result roots below."""
import re, sys, subprocess
from pathlib import Path
def fnv(b):
    h=0xcbf29ce484222325
    for x in b: h=((h^x)*0x100000001b3)&0xffffffffffffffff
    return h
def blank(t):
    out=[]
    for line in t.splitlines(keepends=True):
        i=line.find('"wall_seconds":')
        if i>=0:
            k=i+len('"wall_seconds":'); comma=',' if line.rstrip().endswith(',') else ''
            nl='\n' if line.endswith('\n') else ''
            line=line[:k]+' 0'+comma+nl
        out.append(line)
    return ''.join(out)
def to_old(t):
    t=re.sub(r'"seed": "(\d+)"', r'"seed": \1', t)
    lines=t.splitlines(keepends=True); out=[]
    for line in lines:
        if re.search(r'"(goal_starts|mean_steps_success_non_goal|mean_steps_capped_non_goal)":', line):
            continue
        out.append(line)
    # an object's last field loses its comma
    res=[]
    for i,line in enumerate(out):
        if i+1<len(out) and out[i+1].strip().startswith('}') and line.rstrip().endswith(','):
            line=line.rstrip()[:-1]+'\n'
        res.append(line)
    return ''.join(res)
golden=subprocess.run(['git','-C','/work/wt-newuser-a','show','b9adbea:xtask/tests/data/golden.txt'],capture_output=True,text=True).stdout
exp={}
for l in golden.splitlines():
    a,b=l.rsplit(' ',1); exp[a]=b
ok=bad=0
for prof,root in [('quick','/tmp/nua-new-quick/results'),('mc-50-runs-4','/tmp/nua-new-mc50/results')]:
    for p in sorted(Path(root).rglob('*')):
        if not p.is_file(): continue
        key=f"{prof} {p.relative_to(root)}"
        h=f"{fnv(blank(to_old(p.read_text())).encode()):016x}"
        if exp.get(key)==h: ok+=1
        else: bad+=1; print('DIFF',key,exp.get(key),h)
print(f"{ok} files match the old golden hashes byte for byte after undoing the format change; {bad} differ; {len(exp)} in old golden")
