dataset: scene
output: &o o
*o : x
---
output: other
