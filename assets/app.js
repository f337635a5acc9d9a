// {"bridge": {"model": "beam"}}
