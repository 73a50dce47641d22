"""Writing a watched file so that its watcher sees the change (a later modification time on request)."""

import os


def write(path, text, bump_ns=0):
    """Write `text` to `path`; with `bump_ns`, move its modification time that much later."""
    path.write_text(text)
    if bump_ns:  # make sure the modification time differs even on coarse-grained file systems
        st = os.stat(path)
        os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + bump_ns))
