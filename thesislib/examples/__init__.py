"""Small environments written the way a reader would write their own (see the chapter "Your own problem").

* :mod:`.sliding_puck`  a puck pushed across a walled table, then sliding to rest (2-D descriptor)
"""
