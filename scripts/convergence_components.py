#!/usr/bin/env python3
"""Prints the K components (A11 ... D66) of every level of `foldmat converge` JSON files, with
the change against the level before, as Markdown tables (used by scripts/speed-vs-error.sh)."""
import json,sys
for fn in sys.argv[1:]:
    for series in json.load(open(fn)):
        st=series['study']; L=st['levels']
        print(f"## {st['pattern']} ({series['series']})")
        names=[('A11',0,0),('A22',1,1),('A12',0,1),('A66',2,2),('D11',3,3),('D22',4,4),('D12',3,4),('D66',5,5)]
        print('| edge [mm] | vertices | '+' | '.join(n for n,_,_ in names)+' |')
        print('|'+'---|'*(2+len(names)))
        prev=None
        for l in L:
            K=l['stiffness']['k']
            vals=[K[i][j] for _,i,j in names]
            if prev is None:
                cells=['%.5g'%v for v in vals]
            else:
                cells=['%.5g (%+.2f %%)'%(v,100*(v-p)/abs(p)) for v,p in zip(vals,prev)]
            print(f"| {1000*l['edge_length']:.3f} | {l['vertices']} | "+' | '.join(cells)+' |')
            prev=vals
        print()
