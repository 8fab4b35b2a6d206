quatfeat_add_app(quatfeat-linearity)
