"""Reading results.json (tools/experiments/experiments.py reproduce) so that a
gap is reported as 'file: a.b.c: what is wrong'."""
import math

from biped_experiments import files


class Node:
    """A JSON value with the file and the path it came from."""

    def __init__(self, value, file, path=""):
        self.value, self.file, self.path = value, file, path

    @classmethod
    def read(cls, path):
        return cls(files.read_json(path), path)

    def error(self, what):
        where = f"{self.path}: " if self.path else ""
        return files.InputError(f"{self.file}: {where}{what}")

    def __getitem__(self, key):
        child = f"{self.path}.{key}" if self.path else str(key)
        if isinstance(key, int):
            if not isinstance(self.value, list):
                raise self.error("expected a list")
            if not -len(self.value) <= key < len(self.value):
                raise Node(None, self.file, child).error("missing (list too short)")
            return Node(self.value[key], self.file, child)
        if not isinstance(self.value, dict):
            raise self.error("expected an object")
        if key not in self.value:
            raise Node(None, self.file, child).error("missing")
        return Node(self.value[key], self.file, child)

    def has(self, key):
        return isinstance(self.value, dict) and key in self.value

    def num(self):
        v = self.value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.error(f"expected a finite number, got {v!r}")
        return float(v)

    def num_or_none(self):
        return None if self.value is None else self.num()

    def text_number(self):
        """A number written as text (the gait files' '# key=value' header)."""
        try:
            return float(self.value)
        except (TypeError, ValueError):
            raise self.error(f"expected a number, got {self.value!r}")

    def string(self):
        if not isinstance(self.value, str):
            raise self.error(f"expected a string, got {self.value!r}")
        return self.value

    def string_or_none(self):
        return None if self.value is None else self.string()

    def boolean(self):
        if not isinstance(self.value, bool):
            raise self.error(f"expected true or false, got {self.value!r}")
        return self.value

    def items(self):
        if not isinstance(self.value, list):
            raise self.error("expected a list")
        return [self[k] for k in range(len(self.value))]

    def numbers(self):
        return [n.num() for n in self.items()]

    def numbers_or_none(self):
        return [n.num_or_none() for n in self.items()]

    def mapping(self):
        if not isinstance(self.value, dict):
            raise self.error("expected an object")
        return {key: self[key] for key in self.value}
