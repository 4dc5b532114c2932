"""Disk obstacles: exact clearance of every link (disks), and Figure 3's classes for any chain (classes)."""
