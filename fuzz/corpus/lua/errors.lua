local ok, e = pcall(lm.spec, "sphere:r=x")
return ok, e, getmetatable(lm.sphere(1))
