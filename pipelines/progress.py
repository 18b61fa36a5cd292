"""A progress bar on stderr for the pipelines: one line redrawn in a terminal, a line per step elsewhere
(logs, CI), counts and the estimated time left from the rate so far."""
import sys
import time


class Progress:
    def __init__(self, label, total, stream=None, width=30):
        self.label, self.total, self.done, self.width = label, max(0, int(total)), 0, width
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.monotonic()

    def line(self, note=""):
        elapsed = time.monotonic() - self.started
        share = self.done / self.total if self.total else 1.0
        filled = int(round(self.width * share))
        left = f", {elapsed * (self.total - self.done) / self.done:.0f} s left" if 0 < self.done < self.total else ""
        text = (f"{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} "
                f"{elapsed:.0f} s{left}")
        return f"{text} {note}".rstrip()

    def step(self, count=1, note=""):
        self.done = min(self.total, self.done + count)
        if self.tty:
            self.stream.write("\r\x1b[K" + self.line(note))
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(self.line(note) + "\n")
        self.stream.flush()
