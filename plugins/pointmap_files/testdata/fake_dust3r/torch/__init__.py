"""The few torch calls export_dust3r_pointmaps.py makes, on numpy arrays."""
import numpy as np

float32 = np.float32


class Tensor:
    def __init__(self, array):
        self.array = np.asarray(array)

    def detach(self):
        return self

    def cpu(self):
        return self

    def numpy(self):
        return self.array


def tensor(values, dtype=None):
    return Tensor(np.asarray(values, dtype=dtype))
