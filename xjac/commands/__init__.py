"""What each `xjac` command does, as one library function a CLI command calls: read its inputs,
check its bounds and outputs before any work, do the work, and return an `Outcome` (the --json
document, the text lines for stdout, the messages for stderr, and whether it met every requirement).
Nothing here prints; cli/ prints what it gets."""
