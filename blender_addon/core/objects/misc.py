"""(being written)"""


def _not_yet(values, seed):
    raise NotImplementedError("this kind's generator is not written yet")


chain = rock = concrete_block = _not_yet
