# diameshd: see below
