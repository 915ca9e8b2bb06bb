"""What leaves or enters the process as files: MCAP logs written and read, frames rendered off-screen and MP4
videos, figures, and the file rules (write only what the user named, atomically). Built on ``sim`` and ``model``.
"""
