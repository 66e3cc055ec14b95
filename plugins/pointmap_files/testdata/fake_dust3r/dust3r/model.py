class AsymmetricCroCo3DStereo:
    @classmethod
    def from_pretrained(cls, name):
        return cls()

    def to(self, device):
        return self
