#!/usr/bin/env python3
"""Import cycles between the modules of each crate named on the command line, from the
`use crate::` / `super::` / `crate::x::` paths of its src/ files (test modules left out).

Usage: python3 scripts/module-cycles.py neck-io neck-sim neck-host host-trainer paper-report firmware-sim
Prints one line per crate: "cycles: none" or the modules of each cycle."""
import os,re,sys
def modules(src):
    mods={}
    for root,_,files in os.walk(src):
        for f in files:
            if not f.endswith('.rs'): continue
            p=os.path.join(root,f); rel=os.path.relpath(p,src)[:-3]
            parts=rel.split('/')
            if parts[-1] in ('mod','lib','main'): parts=parts[:-1]
            if parts and parts[-1]=='tests' or 'tests' in parts: continue
            mods[tuple(parts)]=p
    return mods
def strip_tests(s):
    i=s.find('#[cfg(test)]\nmod tests {')
    return s if i<0 else s[:i]
for crate in sys.argv[1:]:
    src=os.path.join(crate,'src'); mods=modules(src); edges={m:set() for m in mods}
    for m,p in mods.items():
        s=strip_tests(open(p).read())
        s=re.sub(r'//[^\n]*','',s)
        for mt in re.finditer(r'\b(crate|super)((?:::[a-z_][a-z0-9_]*)+)',s):
            base=[] if mt.group(1)=='crate' else list(m[:-1]) if not p.endswith('mod.rs') else list(m[:-1])
            if mt.group(1)=='super' and not (p.endswith('mod.rs') or p.endswith('lib.rs')): base=list(m[:-1])
            segs=mt.group(2).split('::')[1:]
            # longest prefix that is a module
            t=None
            for k in range(len(segs),0,-1):
                c=tuple(base+segs[:k])
                if c in mods: t=c;break
            if t and t!=m and not (len(t)<len(m) and m[:len(t)]==t):
                edges[m].add(t)
        # also use-groups: use super::{a, b}
        for mt in re.finditer(r'\b(crate|super)::\{([^}]*)\}',s):
            base=[] if mt.group(1)=='crate' else list(m[:-1])
            for it in mt.group(2).split(','):
                it=it.strip().split('::')[0]
                c=tuple(base+[it])
                if c in mods and c!=m: edges[m].add(c)
    # cycles via DFS (SCCs)
    idx={};low={};st=[];on=set();out=[];n=[0]
    def sc(v):
        idx[v]=low[v]=n[0];n[0]+=1;st.append(v);on.add(v)
        for w in edges[v]:
            if w not in idx: sc(w);low[v]=min(low[v],low[w])
            elif w in on: low[v]=min(low[v],idx[w])
        if low[v]==idx[v]:
            comp=[]
            while True:
                w=st.pop();on.discard(w);comp.append(w)
                if w==v:break
            if len(comp)>1: out.append(comp)
    for v in edges:
        if v not in idx: sc(v)
    print(crate, 'cycles:', ['  <-> '.join('::'.join(x) or 'lib' for x in c) for c in out] or 'none')
