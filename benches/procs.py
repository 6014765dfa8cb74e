"""A supervisor's processes, for the bench scripts that strike them (faults.py, soak.py): its
children by name, and the files of its run still on the machine."""
import glob
import os
import tempfile


def children(pid):
    """(pid, comm) of every child of `pid`."""
    out = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            kids = open(f"/proc/{pid}/task/{task}/children").read().split()
        except OSError:
            continue
        for k in kids:
            try:
                out.append((int(k), open(f"/proc/{k}/comm").read().strip()))
            except OSError:
                pass
    return out


def pid_of(sup, name):
    """The pid of the supervisor's service `name` (/proc's comm holds 15 characters)."""
    return next((p for p, n in children(sup) if n == name[:15]), None)


def run_files(sup):
    """The run's iceoryx2 shared-memory files and its run directories."""
    shm = glob.glob(f"/dev/shm/sk{sup}x*")
    tmp = glob.glob(os.path.join(tempfile.gettempdir(), f"seeker-run-{sup}x*"))
    return shm, tmp
