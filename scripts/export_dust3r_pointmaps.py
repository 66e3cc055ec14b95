#!/usr/bin/env python3
"""Writes DUSt3R / MASt3R global-alignment pointmaps in the layout the pointmap_files plugin reads.

For every image of the scene it writes, into OUT:
  <image stem>.npy       float32 (H, W, 3): world points per pixel (NaN where there is none)
  <image stem>_conf.npy  float32 (H, W): the per-pixel confidence

Usage (inside a DUSt3R checkout, with its dependencies installed; pointmap_files_test runs it against
a stand-in for DUSt3R, plugins/pointmap_files/testdata/fake_dust3r, to check the layout it writes):
  python export_dust3r_pointmaps.py --images frames/ --out pointmaps/ \
      [--model naver/DUSt3R_ViT_LARGE_512_dpt] [--poses traj_w_c.txt] [--size 512] [--niter 300]

With --poses (one row-major 4x4 camera-to-world matrix per line, one line per image in sorted
order, OpenCV camera axes) the alignment keeps the dataset's poses, so the pointmaps are in the
dataset's world frame and can be used beyond association (by the optimiser). Without it they are
in DUSt3R's own frame and scale, which the association alone does not mind.

DUSt3R works at its own resolution (e.g. 512x384); the plugin resizes each pointmap to the frame's
size with nearest neighbour and says so.
"""
import argparse
import os
import sys

import numpy as np


def natural_key(name):
    stem = os.path.splitext(name)[0]
    digits = ""
    while stem and stem[-1].isdigit():
        digits = stem[-1] + digits
        stem = stem[:-1]
    return (stem, int(digits) if digits else -1, name)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--images", required=True, help="folder of the sequence's colour images")
    parser.add_argument("--out", required=True, help="folder to write <stem>.npy and <stem>_conf.npy into")
    parser.add_argument("--model", default="naver/DUSt3R_ViT_LARGE_512_dpt")
    parser.add_argument("--poses", help="camera-to-world 4x4 per line, to keep the dataset's world frame")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--niter", type=int, default=300)
    parser.add_argument("--scene-graph", default="swin-5", help="DUSt3R pair graph, e.g. complete, swin-5")
    parser.add_argument("--device", default="cuda")
    args = parser.parse_args()

    try:
        import torch
        from dust3r.cloud_opt import GlobalAlignerMode, global_aligner
        from dust3r.image_pairs import make_pairs
        from dust3r.inference import inference
        from dust3r.model import AsymmetricCroCo3DStereo
        from dust3r.utils.image import load_images
    except ImportError as e:
        sys.exit(f"export_dust3r_pointmaps: DUSt3R is not importable ({e}); run inside a DUSt3R checkout")

    names = sorted((n for n in os.listdir(args.images)
                    if n.lower().endswith((".png", ".jpg", ".jpeg"))), key=natural_key)
    if not names:
        sys.exit(f"export_dust3r_pointmaps: no images in {args.images}")
    paths = [os.path.join(args.images, n) for n in names]
    os.makedirs(args.out, exist_ok=True)

    model = AsymmetricCroCo3DStereo.from_pretrained(args.model).to(args.device)
    images = load_images(paths, size=args.size)
    pairs = make_pairs(images, scene_graph=args.scene_graph, prefilter=None, symmetrize=True)
    output = inference(pairs, model, args.device, batch_size=1)
    scene = global_aligner(output, device=args.device, mode=GlobalAlignerMode.PointCloudOptimizer)
    if args.poses:
        rows = [np.array([float(v) for v in line.split()], dtype=np.float64).reshape(4, 4)
                for line in open(args.poses) if line.strip()]
        if len(rows) != len(names):
            sys.exit(f"export_dust3r_pointmaps: {len(rows)} poses for {len(names)} images")
        scene.preset_pose([torch.tensor(m, dtype=torch.float32) for m in rows])
    scene.compute_global_alignment(init="mst", niter=args.niter, schedule="cosine", lr=0.01)

    points = scene.get_pts3d()
    confidences = scene.get_conf() if hasattr(scene, "get_conf") else [c for c in scene.im_conf]
    for name, pts, conf in zip(names, points, confidences):
        stem = os.path.splitext(name)[0]
        pts = pts.detach().cpu().numpy().astype(np.float32)
        conf = conf.detach().cpu().numpy().astype(np.float32)
        if pts.ndim != 3 or pts.shape[2] != 3 or conf.shape != pts.shape[:2]:
            sys.exit(f"export_dust3r_pointmaps: unexpected shapes {pts.shape} / {conf.shape} for {name}")
        pts[~np.isfinite(pts).all(axis=2)] = np.nan
        for suffix, array in (("", pts), ("_conf", conf)):
            target = os.path.join(args.out, f"{stem}{suffix}.npy")
            temporary = os.path.join(args.out, f".{stem}{suffix}.tmp.npy")
            np.save(temporary, np.ascontiguousarray(array))
            os.replace(temporary, target)  # never a half-written file under the final name
    print(f"wrote {len(names)} pointmaps to {args.out}")


if __name__ == "__main__":
    main()
