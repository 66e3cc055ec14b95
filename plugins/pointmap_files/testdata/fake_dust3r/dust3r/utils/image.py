import os


def load_images(paths, size):
    return [{"idx": i, "path": p, "stem": os.path.splitext(os.path.basename(p))[0]} for i, p in enumerate(paths)]
