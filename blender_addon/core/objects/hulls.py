"""(being written)"""


def _not_yet(values, seed):
    raise NotImplementedError("this kind's generator is not written yet")


boat = wreck = _not_yet
