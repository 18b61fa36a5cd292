"""Files written whole or not at all: a temporary sibling, renamed into place when complete."""
import os
import pathlib


def write_atomically(path, data, overwrite=True, parents=True):
    """Writes `data` (str as UTF-8, or bytes) to `path` through a hidden sibling renamed over it, so that the
    path holds either its old content or the whole new one. With overwrite=False an existing file is an
    error (FileExistsError) and is left as it is; with parents=False a missing folder is one
    (FileNotFoundError). Returns the path."""
    path = pathlib.Path(path)
    if not overwrite and (path.exists() or path.is_symlink()):
        raise FileExistsError(f"{path}: exists")
    if parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        with open(tmp, "xb") as f:  # the umask's mode, as any file
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
        if overwrite:
            os.replace(tmp, path)
        else:
            os.link(tmp, path)  # fails if the path appeared meanwhile
            os.unlink(tmp)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
