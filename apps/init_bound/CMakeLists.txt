quatfeat_add_app(quatfeat-init-bound)
