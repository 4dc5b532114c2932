"""The xjac command line: thin typer commands over the xjac library."""
