"""The one exception the package raises for bad input, and the JSON reader that raises it."""
import json


class DatasetError(ValueError):
    """A file of a dataset is missing or malformed: the message names the file and the field."""

    def __init__(self, path, field, message):
        self.path = str(path)
        self.field = field
        text = f"{path}: {field}: {message}" if field else f"{path}: {message}"
        super().__init__(text)


def read_json(path):
    """The parsed JSON of a file; a DatasetError naming the file (and the line) if it cannot be read or parsed."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as error:
        raise DatasetError(path, "", error.strerror) from None
    except json.JSONDecodeError as error:
        raise DatasetError(path, f"line {error.lineno}", f"not JSON: {error.msg}") from None
    except UnicodeDecodeError:
        raise DatasetError(path, "", "not UTF-8 text") from None
