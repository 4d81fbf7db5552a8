local g = lm.voxelise(lm.sphere(0.5), {res = 8})
return g:leaf_count(), lm.extract(g):info().genus
