"""A clock a test sets by hand, for code that takes `now=time.monotonic`."""


class ManualClock:
    def __init__(self, t: float = 0.0):
        self.t = t

    def __call__(self) -> float:
        return self.t
