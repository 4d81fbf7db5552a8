local s = lm.cube(1) - lm.sphere(0.6)
return s:describe(), s:distance(0, 0, 0.4)
