dataset:
  path: room
  width: 320
  height: 240
  test_every: 8
output: out/room
segmenter:  {plugin: org.ccgs.segmenter.rgbd}
pointmap:   {plugin: org.ccgs.pointmap.depth}
associator: {plugin: org.ccgs.associator.pointmap}
optimizer:  {plugin: org.ccgs.optimizer.ccgs, options: {iterations: 3000, lr: [1, 2]}}
export:
  formats: [ply, glb]
  per_object: true
