local u = lm.sphere(0.1)
for i = 1, 200 do u = u + lm.sphere(0.01):translate(i / 200, 0, 0) end
return u:bounds()
