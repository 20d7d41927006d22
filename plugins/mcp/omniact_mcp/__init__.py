"""MCP (Model Context Protocol) both ways; see docs/service.md.

- :mod:`.server`: ``omniact mcp serve`` - a deployment's skills as MCP tools.
- :mod:`.client`: ``[settings.mcp.servers.NAME]`` - an MCP server's tools as cyber skills.
"""
