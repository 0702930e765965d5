"""Classify `perf annotate --stdio -l` sections by the source file of their most-sampled lines."""
import re, sys
from collections import defaultdict

def sections(path):
    L = open(path).read().split('\n')
    summ = []
    cur = None
    for i, l in enumerate(L):
        if l.startswith('Sorted summary'):
            cur = []
            summ.append(cur)
            continue
        m = re.search(r'\((\d+) samples', l)
        if m and 'Disassembly of' in l:
            sym = ''
            for k in range(i, min(i + 12, len(L))):
                mm = re.search(r'<(.*)>:$', L[k])
                if mm:
                    sym = mm.group(1)
                    break
            lines = summ[-1] if summ else []
            yield int(m.group(1)), sym, lines
            cur = None
            continue
        if cur is not None:
            mm = re.match(r'\s+([\d.]+) (\S+):\d+', l)
            if mm:
                cur.append((float(mm.group(1)), mm.group(2)))

RULES = [
    ('pair forces', ['pair_kernel.rs', 'f64x8.rs', 'pair_contacts.rs']),
    ('per-particle pass (walls, kicks)', ['integrate.rs', 'wall_contacts.rs']),
    ('neighbour rebuild', ['neighbour.rs', 'rebuild.rs', 'quicksort.rs', 'smallsort.rs', 'pivot.rs']),
    ('mesh contacts', ['mesh_tool.rs', 'mesh_contacts.rs', 'bvh_tree.rs', 'bvh_traverse.rs', 'bvec3.rs']),
    ('soil window', ['soil_window.rs', 'plough.rs', 'sip.rs']),
    ('allocation, copies', ['malloc.c', 'memset-vec-unaligned-erms.S', 'memmove-vec-unaligned-erms.S']),
    ('thread pool', ['registry.rs', 'deque.rs', 'latch.rs', 'futex.rs', 'syscall-template.S', 'syscall.S', 'job.rs', 'epoch.rs', 'sleep']),
]

def classify(sym, lines):
    if 'pair_kernel' in sym:
        return 'pair forces'
    score = defaultdict(float)
    for pct, f in lines:
        for name, files in RULES:
            if f in files:
                score[name] += pct
    if 'sort' in sym:
        return 'neighbour rebuild'
    if 'Tool::' in sym:
        return 'mesh contacts'
    if 'malloc' in sym or 'memset' in sym or 'memcpy' in sym or 'free' in sym:
        return 'allocation, copies'
    if 'rayon_core' in sym or 'crossbeam' in sym or 'sched' in sym:
        return 'thread pool'
    return max(score, key=score.get) if score else 'other'

res = {}
for path in sys.argv[1:]:
    tot = defaultdict(int)
    n = 0
    for s, sym, lines in sections(path):
        tot[classify(sym, lines)] += s
        n += s
    res[path] = (tot, n)
names = [r[0] for r in RULES] + ['other']
print('| phase | ' + ' | '.join(res) + ' |')
print('|---|' + '---|' * len(res))
for k in names:
    print(f'| {k} | ' + ' | '.join(f'{100 * t[k] / n:.1f} %' for t, n in res.values()) + ' |')
print('| samples | ' + ' | '.join(str(n) for _, n in res.values()) + ' |')
