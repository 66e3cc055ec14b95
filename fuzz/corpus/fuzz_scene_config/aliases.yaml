dataset: &d scene
output: o
segmenter:
  plugin: &p x
  options:
    a: &big "xxxxxxxxxxxxxxxx"
    b: [*big, *big, *big, *big]
    c: &l [*big, *big, *big]
    e: [*l, *l, *l, *l]
