"""A global aligner whose result is fabricated: image i, pixel (x, y) -> (x, y, 10 + i)."""
import numpy as np
import torch

WIDTH, HEIGHT = 6, 4


class GlobalAlignerMode:
    PointCloudOptimizer = "PointCloudOptimizer"


class _Scene:
    def __init__(self, images):
        self.images = images
        self.offsets = [np.zeros(3) for _ in images]
        self.im_conf = [torch.Tensor(np.full((HEIGHT, WIDTH), 1.0 + i, np.float32)) for i in range(len(images))]

    def preset_pose(self, poses):
        assert len(poses) == len(self.images)
        self.offsets = [p.numpy()[:3, 3].astype(np.float64) for p in poses]

    def compute_global_alignment(self, init, niter, schedule, lr):
        pass

    def get_pts3d(self):
        out = []
        for i, offset in enumerate(self.offsets):
            ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH]
            pts = np.stack([xs, ys, np.full_like(xs, 10 + i)], axis=2).astype(np.float32) + offset.astype(np.float32)
            if i == 1:
                pts[0, 0] = np.nan
            out.append(torch.Tensor(pts))
        return out


def global_aligner(output, device, mode):
    return _Scene(output["images"])
