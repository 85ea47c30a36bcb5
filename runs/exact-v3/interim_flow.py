"""Flow (B), Σ(s − 1)/Στ over avalanches of s ≥ 2, from a run folder's outflow.csv between two steps,
avalanches grouped by the paper's gap of 3000 steps (5 µs each), with the error of a ratio of
sums over independent avalanches, as `magpile report` does; for runs not yet finished.
Usage: python3 runs/exact-v3/interim_flow.py RUN_DIR FIRST_STEP [LAST_STEP]"""
import sys,csv,math
d=sys.argv[1]; lo=int(sys.argv[2]); hi=int(sys.argv[3]) if len(sys.argv)>3 else 10**12
steps=sorted(int(r['step']) for r in csv.DictReader(open(d+"/outflow.csv")) if lo<=int(r['step'])<=hi)
av=[]; cur=[steps[0]]
for s in steps[1:]:
    if s-cur[-1] < 3000: cur.append(s)
    else: av.append(cur); cur=[s]
av.append(cur)
S=[len(a)-1 for a in av if len(a)>=2]; T=[(a[-1]-a[0])*5e-6 for a in av if len(a)>=2]
n=len(S); f=sum(S)/sum(T); mT=sum(T)/n
err=math.sqrt(sum((a-f*b)**2 for a,b in zip(S,T))/(n-1)/n)/mT
print(f"{d}: steps {lo}-{min(hi,steps[-1])}: {len(av)} avalanches, {n} with s>=2, flow B = {f:.0f} ± {err:.0f}")
