def make_pairs(images, scene_graph, prefilter, symmetrize):
    return [(a, b) for a in images for b in images if a is not b]
