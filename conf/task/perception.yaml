name: perception
