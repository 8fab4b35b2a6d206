quatfeat_add_app(quatfeat-numeric-edges)
