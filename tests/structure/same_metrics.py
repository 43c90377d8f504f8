#!/usr/bin/env python3
"""metrics.csv of two tests/structure/two_fits.sh outputs, equal outside the timing columns
(any column whose name has `second`, `wall` or `time`): prints SAME/DIFF per config, exits 1 on
any difference."""
import sys,glob,os,csv
a,b=sys.argv[1],sys.argv[2]
bad=0;n=0
for d in sorted(os.listdir(a)):
    pa=glob.glob(f'{a}/{d}/*/metrics.csv')
    if not pa: continue
    pb=glob.glob(f'{b}/{d}/*/metrics.csv')
    if not pb: print('MISSING',d); bad+=1; continue
    ra=list(csv.reader(open(pa[0]))); rb=list(csv.reader(open(pb[0])))
    if ra[0]!=rb[0]: print('HEADER',d); bad+=1; continue
    keep=[i for i,h in enumerate(ra[0]) if not any(t in h for t in ('second','wall','time'))]
    ok = len(ra)==len(rb) and all([r[i] for i in keep]==[s[i] for i in keep] for r,s in zip(ra,rb))
    n+=1
    print(('SAME ' if ok else 'DIFF ')+d, len(ra)-1,'rows, ignored', [ra[0][i] for i in range(len(ra[0])) if i not in keep])
    bad+= not ok
print(n,'compared,',bad,'differ'); sys.exit(1 if bad else 0)
