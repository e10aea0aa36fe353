import json, sys, os
base, new = sys.argv[1], sys.argv[2]
ok = True
for e in sorted(os.listdir(base)):
    def recs(d):
        out = {}
        for f in sorted(os.listdir(d)):
            if f.startswith('runs') and f.endswith('.jsonl'):
                for line in open(os.path.join(d, f)):
                    if line.strip():
                        r = json.loads(line)
                        k = (r['map'], r['problem'], r['variant'], r['seed'])
                        out[k] = (r['lower_bound'], r['iterations'], [(t[0], t[2]) for t in r['trace']], r['cost'])
        return out
    a, b = recs(os.path.join(base, e)), recs(os.path.join(new, e))
    same_recs = a == b
    ca = open(os.path.join(base, e, 'by_iterations.csv')).read()
    cb = open(os.path.join(new, e, 'by_iterations.csv')).read()
    print(f"{e}: {len(a)} vs {len(b)} runs, records (minus wall times) {'identical' if same_recs else 'DIFFER'}, by_iterations.csv {'byte-identical' if ca == cb else 'DIFFERS'}")
    ok &= same_recs and ca == cb
print("ALL IDENTICAL" if ok else "DIFFERENCES")
