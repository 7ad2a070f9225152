# Type stub of subdiv.xarray (the signatures of subdiv/xarray.py).
from typing import Any

def refine(arr: Any, **kw: Any) -> Any: ...
