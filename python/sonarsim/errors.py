"""The one exception the package raises for bad input."""


class DatasetError(ValueError):
    """A file of a dataset is missing or malformed: the message names the file and the field."""

    def __init__(self, path, field, message):
        self.path = str(path)
        self.field = field
        text = f"{path}: {field}: {message}" if field else f"{path}: {message}"
        super().__init__(text)
