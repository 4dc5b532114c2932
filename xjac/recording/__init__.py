"""MCAP logs: topics and schemas (schemas), writing a Run (writer), reading one back (reader).

The only place mcap is imported.
"""
