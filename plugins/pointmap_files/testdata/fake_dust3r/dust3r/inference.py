def inference(pairs, model, device, batch_size):
    images = []
    for a, _ in pairs:
        if all(a is not seen for seen in images):
            images.append(a)
    return {"images": images}
